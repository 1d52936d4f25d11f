#include "agent/task/episode.h"

#include <optional>

namespace armtwin::agent {
namespace {

using Clock = std::chrono::steady_clock;

TraceRow MakeTraceRow(const sim::Trajectory& trajectory, const TrackingTask& task, const sim::TwinState& state) {
  TraceRow row;
  row.step = state.step;
  row.p_desired = trajectory.points()[static_cast<std::size_t>(task.step())].p_WE;
  row.p_actual = state.p_WE;
  row.joint_error = task.joint_error();
  row.torque = state.applied_torque;
  row.disturbance = state.disturbance_torque;
  row.command = state.command;
  return row;
}

}  // namespace

EpisodeStart StartOf(const sim::Trajectory& trajectory, EpisodeStart start) {
  start.q0 = trajectory.points().front().q;
  start.qd0 = trajectory.points().front().qd;
  return start;
}

void Summarise(const TrackingTask& task, Clock::time_point start_time, EpisodeReport* report) {
  report->position_rmse = task.position_rmse();
  report->max_position_error = task.max_position_error();
  report->return1 = task.return1();
  report->return2 = task.return2();
  report->seconds = std::chrono::duration<double>(Clock::now() - start_time).count();
}

EpisodeReport RunEvaluation(Environment& env, const sim::ArmModel& model, const TaskConfig& task_config,
                            const sim::Trajectory& trajectory, const EpisodeStart& start, const Actor& act,
                            const std::function<void(const TraceRow&)>& trace, AtLimits at_limits) {
  const auto start_time = Clock::now();
  TrackingTask task(task_config, trajectory);
  env.AnnouncePath(start.episode, trajectory);
  sim::TwinState state = env.Reset(StartOf(trajectory, start));
  task.Begin(state);
  EpisodeReport report;
  while (!task.done()) {
    // A realtime environment that already holds a newer state skips this
    // one: a command for it would answer an old state (deploy, docs/deploy.md).
    if (!env.Behind()) {
      const sim::Vector3 torque = act(task, state);
      env.Send(torque);
      task.RecordCommand(torque);
    }
    state = env.Receive();
    task.Advance(state);
    if (trace) trace(MakeTraceRow(trajectory, task, state));
    ++report.steps;
    report.max_joint_rate = report.max_joint_rate.cwiseMax(state.qd.cwiseAbs());
    if (const std::optional<sim::LimitViolation> violation = sim::FindJointLimitViolation(model, state)) {
      const std::string what = "step " + std::to_string(state.step) + ": " + violation->message;
      if (report.limit_violation_steps++ == 0) {
        report.first_limit_violation_step = state.step;
        report.first_limit_violation = what;
      }
      if (at_limits == AtLimits::kEnd) {
        report.terminated = true;
        report.termination = what;
        break;
      }
    }
  }
  Summarise(task, start_time, &report);
  return report;
}

}  // namespace armtwin::agent
