#include "nullspace/reactive/task_stack.hpp"

namespace nullspace::reactive {

const char* to_string(TaskKind kind) {
  switch (kind) {
    case TaskKind::Pose:
      return "pose";
    case TaskKind::CenterOfMass:
      return "center_of_mass";
    case TaskKind::Posture:
      return "posture";
    case TaskKind::Obstacle:
      return "obstacle";
    case TaskKind::Custom:
      return "custom";
  }
  return "?";
}

TaskStack::TaskStack(int dof, int max_tasks, int max_rows)
    : J_(Eigen::MatrixXd::Zero(max_rows, dof)), xd_(Eigen::VectorXd::Zero(max_rows)), info_(max_tasks) {}

int TaskStack::add(TaskKind kind, int rows, int level, double activation, double priority_weight,
                   double alpha, int source) {
  if (count_ >= max_tasks() || rows < 0 || rows_ + rows > max_rows()) return -1;
  if (count_ > 0 && level < info_[count_ - 1].level) return -1;
  TaskInfo& t = info_[count_];
  t.kind = kind;
  t.row = rows_;
  t.rows = rows;
  t.level = level;
  t.activation = activation < 0.0 ? 0.0 : (activation > 1.0 ? 1.0 : activation);
  t.priority_weight = priority_weight;
  t.alpha = alpha < 0.0 ? 0.0 : (alpha > 1.0 ? 1.0 : alpha);
  t.source = source;
  rows_ += rows;
  return count_++;
}

}  // namespace nullspace::reactive
