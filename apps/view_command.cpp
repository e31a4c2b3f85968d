// nullspace view DIR [--port N]
// Serves a run's, a compare's or a study's folder on 127.0.0.1 over HTTP (GET and HEAD of its
// files, nothing outside it), for replay pages whose meshes are files beside them. Prints the
// address and the replay pages found; runs until interrupted (Ctrl-C: exit 0).
#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "apps/commands.hpp"
#include "nullspace/models/error.hpp"

namespace nullspace::apps {
namespace {

namespace fs = std::filesystem;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) {
  g_stop = 1;
}

struct ViewArgs {
  std::string dir;
  int port = 8765;
};

std::string content_type(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".csv") return "text/csv; charset=utf-8";
  if (ext == ".md" || ext == ".txt" || ext == ".yaml" || ext == ".obj") return "text/plain; charset=utf-8";
  if (ext == ".dae") return "model/vnd.collada+xml";
  return "application/octet-stream";
}

// The request target as a path inside root, or empty when it is not one (.., bad escapes).
std::string decode_target(const std::string& target) {
  std::string path = target.substr(0, target.find_first_of("?#"));
  std::string out;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (path[i] == '%') {
      if (i + 2 >= path.size() || !std::isxdigit(static_cast<unsigned char>(path[i + 1])) ||
          !std::isxdigit(static_cast<unsigned char>(path[i + 2])))
        return {};
      out += static_cast<char>(std::stoi(path.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += path[i];
    }
  }
  if (out.empty() || out[0] != '/' || out.find('\0') != std::string::npos) return {};
  for (const auto& part : fs::path(out)) {
    if (part == "..") return {};
  }
  return out;
}

std::string listing(const fs::path& root, const fs::path& dir, const std::string& url) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir))
    names.push_back(e.path().filename().string() + (e.is_directory() ? "/" : ""));
  std::sort(names.begin(), names.end());
  std::string html =
      "<!doctype html><meta charset=\"utf-8\"><title>" + url + "</title><h1>" + url + "</h1><ul>";
  if (dir != root) html += "<li><a href=\"../\">../</a></li>";
  for (const std::string& n : names) html += "<li><a href=\"" + n + "\">" + n + "</a></li>";
  return html + "</ul>";
}

void send_all(int fd, const std::string& data) {
  std::size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return;
    sent += static_cast<std::size_t>(n);
  }
}

void respond(int fd, int status, const std::string& reason, const std::string& type, const std::string& body,
             bool head) {
  std::string h = fmt::format(
      "HTTP/1.1 {} {}\r\nContent-Type: {}\r\nContent-Length: {}\r\nCache-Control: no-cache\r\n"
      "Connection: close\r\n\r\n",
      status, reason, type, body.size());
  send_all(fd, head ? h : h + body);
}

void serve_one(int fd, const fs::path& root) {
  std::string request;
  char buffer[4096];
  while (request.find("\r\n\r\n") == std::string::npos && request.size() < 65536) {
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) return;
    request.append(buffer, static_cast<std::size_t>(n));
  }
  std::istringstream line(request.substr(0, request.find("\r\n")));
  std::string method, target;
  line >> method >> target;
  const bool head = method == "HEAD";
  if (method != "GET" && !head) {
    respond(fd, 405, "Method Not Allowed", "text/plain", "only GET and HEAD\n", false);
    return;
  }
  const std::string path = decode_target(target);
  if (path.empty()) {
    respond(fd, 400, "Bad Request", "text/plain", "bad path\n", head);
    return;
  }
  const fs::path file = root / fs::path(path).relative_path();
  std::error_code ec;
  if (fs::is_directory(file, ec)) {
    if (!path.empty() && path.back() != '/') {
      std::string h = "HTTP/1.1 301 Moved Permanently\r\nLocation: " + path +
                      "/\r\nContent-Length: 0\r\nConnection: close\r\n\r\n";
      send_all(fd, h);
      return;
    }
    respond(fd, 200, "OK", "text/html; charset=utf-8", listing(root, file, path), head);
    return;
  }
  std::ifstream in(file, std::ios::binary);
  if (!fs::is_regular_file(file, ec) || !in) {
    respond(fd, 404, "Not Found", "text/plain", "not found\n", head);
    return;
  }
  std::ostringstream body;
  body << in.rdbuf();
  respond(fd, 200, "OK", content_type(file), body.str(), head);
}

int view(const ViewArgs& args) {
  const fs::path root = fs::weakly_canonical(args.dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec)) {
    throw InputError(
        fmt::format("{}: not a folder (expected the output folder of run, compare or study)", args.dir));
  }
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error(fmt::format("view: socket: {}", std::strerror(errno)));
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = htons(static_cast<std::uint16_t>(args.port));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 || ::listen(fd, 64) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw InputError(fmt::format(
        "--port: cannot listen on 127.0.0.1:{} ({}; expected a free port, or 0 for any)", args.port, why));
  }
  socklen_t length = sizeof address;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  const int port = ntohs(address.sin_port);
  std::vector<std::string> pages;
  for (auto it = fs::recursive_directory_iterator(root, ec); it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (ec) break;
    if (it->is_regular_file() && it->path().extension() == ".html")
      pages.push_back(fs::relative(it->path(), root).string());
    if (pages.size() > 20) break;
  }
  std::sort(pages.begin(), pages.end());
  std::cout << fmt::format("view: serving {} at http://127.0.0.1:{}/ (Ctrl-C stops)\n", root.string(), port);
  for (const std::string& p : pages) std::cout << fmt::format("view:   http://127.0.0.1:{}/{}\n", port, p);
  std::cout.flush();
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
  while (!g_stop) {
    const int client = ::accept(fd, nullptr, nullptr);
    if (client < 0) continue;  // EINTR on a signal: the loop checks g_stop
    timeval timeout{5, 0};
    ::setsockopt(client, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    serve_one(client, root);
    ::close(client);
  }
  ::close(fd);
  std::cout << "view: stopped\n";
  return kExitOk;
}

}  // namespace

Command add_view_command(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand(
      "view", "Serve a run's, compare's or study's folder on 127.0.0.1 for its replay pages (Ctrl-C stops)");
  cmd->add_option("dir", a->dir, "the folder (an output of run -o, compare -o or study -o)")->required();
  cmd->add_option("--port", a->port, "port on 127.0.0.1 (default 8765; 0: any free port)")
      ->check(CLI::Range(0, 65535));
  return [a] { return view(*a); };
}

}  // namespace nullspace::apps
