// The part of a MoveIt SRDF (semantic robot description) that collision checking uses: the
// link pairs its <disable_collisions link1=".." link2=".." reason=".."/> elements name.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace nullspace {

/// The disabled link pairs of an SRDF file, in file order. Throws ModelError (FILE:LINE:COL,
/// one line) for an unreadable file, malformed XML, a root element other than <robot>, or a
/// <disable_collisions> without both link names.
std::vector<std::pair<std::string, std::string>> read_srdf_disabled_collisions(const std::string& path);

/// Text made safe for XML (element text and double-quoted attributes): & < > " as entities.
std::string xml_escape(const std::string& text);

}  // namespace nullspace
