// quadfx-hil's result as the summary JSON (the run's summary + a "hil" object) and as the
// report table printed after a session.
#include <cstdio>
#include <sstream>
#include <string>

#include "quadfx/hil/hil.hpp"

namespace quadfx::hil {

namespace {
using ql_counter = link::StatusCounter;
}  // namespace

nlohmann::json hil_json(const HilOptions& o, const HilResult& r) {
  sim::RunConfig rc = o.run;
  rc.controller = "firmware " + o.controller;
  nlohmann::json j = sim::summary_json(rc, r.run);
  nlohmann::json h;
  h["board"] = r.board_name;
  h["periods"] = r.periods;
  h["damping_periods"] = r.damping_periods;
  h["hold_periods"] = r.hold_periods;
  h["recovered_after_damping"] = r.recovered_after_damping;
  h["stance_periods"] = r.stance_periods;
  h["recovered_after_failsafe"] = r.recovered_after_failsafe;
  h["max_pd_torque_ratio_true_state"] = r.max_torque_bound_ratio;
  h["over_limit_joint_periods_true_state"] = r.over_limit_joint_periods;
  h["board_exit_status"] = r.board_exit_status;
  h["stack_high_water_bytes"] = r.stack_high_water_bytes;
  h["wall_s"] = r.wall_s;
  nlohmann::json counters;
  for (std::size_t i = 0; i < link::kNumStatusCounters; ++i)
    counters[link::status_counter_name(static_cast<link::StatusCounter>(i))] = r.board_counters[i];
  h["board_counters"] = counters;
  h["faults"] = {{"sensor_frames", r.faults.sensor_frames}, {"dropped", r.faults.dropped},
                 {"corrupted", r.faults.corrupted},         {"delayed", r.faults.delayed},
                 {"nan_frames", r.faults.nan_frames},       {"corrupted_accepted", r.faults.corrupted_accepted}};
  const double ticks_to_instr = ticks_to_instructions(o.board, o.icount_shift);
  nlohmann::json stages;
  for (std::size_t i = 0; i < link::kNumStages; ++i) {
    stages[link::stage_name(static_cast<link::Stage>(i))] = {
        {"policy_tick_mean", r.stages.mean_policy[i] * ticks_to_instr},
        {"policy_tick_max", r.stages.max_policy[i] * ticks_to_instr},
        {"other_tick_mean", r.stages.mean_other[i] * ticks_to_instr},
        {"other_tick_max", r.stages.max_other[i] * ticks_to_instr}};
  }
  h["stage_instructions"] = stages;
  if (r.shadow.enabled) {
    const ShadowReport& s = r.shadow;
    h["shadow"] = {{"periods", s.periods},
                   {"actuation_mismatch_periods", s.actuation_mismatch_periods},
                   {"max_abs_diff", {{"q_des_rad", s.max_abs_diff[0]}, {"qd_des_rad_s", s.max_abs_diff[1]},
                                     {"kp", s.max_abs_diff[2]}, {"kd", s.max_abs_diff[3]}, {"tau_ff_nm", s.max_abs_diff[4]}}},
                   {"status_mismatch_periods", s.status_mismatch_periods},
                   {"torque_clamps_board", s.torque_clamps_board},
                   {"torque_clamps_host", s.torque_clamps_host},
                   {"policy_steps", s.policy_steps},
                   {"observation_crc_mismatches", s.observation_crc_mismatches},
                   {"estimator_input_crc_mismatches", s.estimator_input_crc_mismatches},
                   {"action_mismatch_same_input", s.action_mismatch_same_input},
                   {"action_mismatch_any", s.action_mismatch_any},
                   {"max_action_abs_diff", s.max_action_abs_diff}};
  }
  j["hil"] = h;
  return j;
}

std::string format_hil_report(const HilOptions& o, const HilResult& r) {
  sim::RunConfig rc = o.run;
  rc.controller = "firmware " + o.controller;
  std::ostringstream out;
  std::string table = sim::format_summary_table(rc, r.run);
  const std::string from = "quadfx-sim run:";
  if (table.rfind(from, 0) == 0) table.replace(0, from.size(), "quadfx-sim hil:");
  out << table;
  char buf[512];
  std::snprintf(buf, sizeof buf, "  board            %s, %llu periods, %.1f s wall\n", r.board_name.c_str(),
                static_cast<unsigned long long>(r.periods), r.wall_s);
  out << buf;
  const auto c = [&r](link::StatusCounter k) {
    return static_cast<unsigned long long>(r.board_counters[static_cast<std::size_t>(k)]);
  };
  std::snprintf(buf, sizeof buf,
                "  faults injected  %llu sensor frames: %llu dropped, %llu corrupted, %llu delayed, %llu NaN\n",
                static_cast<unsigned long long>(r.faults.sensor_frames), static_cast<unsigned long long>(r.faults.dropped),
                static_cast<unsigned long long>(r.faults.corrupted), static_cast<unsigned long long>(r.faults.delayed),
                static_cast<unsigned long long>(r.faults.nan_frames));
  out << buf;
  std::snprintf(buf, sizeof buf,
                "  board rejected   crc %llu, framing %llu, version %llu, type %llu; seq gaps %llu, late %llu; "
                "corrupted frames used: %llu\n",
                c(ql_counter::CrcErrors), c(ql_counter::FramingErrors), c(ql_counter::VersionErrors),
                c(ql_counter::TypeErrors), c(ql_counter::SeqGaps), c(ql_counter::LateSensorFrames),
                static_cast<unsigned long long>(r.faults.corrupted_accepted));
  out << buf;
  std::snprintf(buf, sizeof buf,
                "  safety           missed %llu, hold %llu, damping entries %llu (%llu periods), recoveries %llu, "
                "NaN rejects %llu, range rejects %llu, torque clamps %llu, position clamps %llu%s\n",
                c(ql_counter::MissedPeriods), static_cast<unsigned long long>(r.hold_periods),
                c(ql_counter::DampingEntries), static_cast<unsigned long long>(r.damping_periods),
                c(ql_counter::Recoveries), c(ql_counter::SensorNanRejects), c(ql_counter::SensorRangeRejects),
                c(ql_counter::TorqueClamps), c(ql_counter::PositionClamps),
                r.damping_periods ? (r.recovered_after_damping ? ", recovered" : ", NOT recovered") : "");
  out << buf;
  std::snprintf(buf, sizeof buf,
                "  failsafe ladder  hold %llu periods; stance %llu entries (%llu periods), %llu recoveries; damping "
                "%llu entries (%llu periods, %llu falling), %llu recoveries%s; self-test failures %llu\n"
                "  PD torque        at the true joint state: max %.3f of the limit, %llu joint-periods above it\n",
                c(ql_counter::HoldPeriods), c(ql_counter::StanceEntries), c(ql_counter::StancePeriods),
                c(ql_counter::StanceRecoveries), c(ql_counter::DampingEntries), c(ql_counter::DampingPeriods),
                c(ql_counter::FallDampingEntries), c(ql_counter::Recoveries),
                r.stance_periods + r.damping_periods ? (r.recovered_after_failsafe ? ", back in run" : ", NOT back in run")
                                                     : "",
                c(ql_counter::SelfTestFailures), r.max_torque_bound_ratio,
                static_cast<unsigned long long>(r.over_limit_joint_periods));
  out << buf;
  if (o.board != "host") {
    const double k = ticks_to_instructions(o.board, o.icount_shift);
    out << "  instructions     per period (QEMU -icount shift " << o.icount_shift << ", mean / max)\n";
    for (std::size_t i = 0; i < link::kNumStages; ++i) {
      std::snprintf(buf, sizeof buf, "    %-12s policy tick %9.0f / %9.0f   other tick %9.0f / %9.0f\n",
                    link::stage_name(static_cast<link::Stage>(i)), r.stages.mean_policy[i] * k,
                    r.stages.max_policy[i] * k, r.stages.mean_other[i] * k, r.stages.max_other[i] * k);
      out << buf;
    }
    std::snprintf(buf, sizeof buf, "  stack            %ld bytes high-water; board exit status %d\n",
                  r.stack_high_water_bytes, r.board_exit_status);
    out << buf;
  }
  if (r.shadow.enabled) {
    const ShadowReport& s = r.shadow;
    std::snprintf(buf, sizeof buf,
                  "  vs host loop     network output differs given identical inputs: %llu of %llu policy steps;\n"
                  "                   inputs differ (obs %llu, estimator %llu); actuation differs in %llu of %llu "
                  "periods (max |dq_des| %.3g rad, |dtau_ff| %.3g Nm); mode/counters differ in %llu;\n"
                  "                   torque clamps board %llu / host %llu\n",
                  static_cast<unsigned long long>(s.action_mismatch_same_input),
                  static_cast<unsigned long long>(s.policy_steps),
                  static_cast<unsigned long long>(s.observation_crc_mismatches),
                  static_cast<unsigned long long>(s.estimator_input_crc_mismatches),
                  static_cast<unsigned long long>(s.actuation_mismatch_periods),
                  static_cast<unsigned long long>(s.periods), s.max_abs_diff[0], s.max_abs_diff[4],
                  static_cast<unsigned long long>(s.status_mismatch_periods),
                  static_cast<unsigned long long>(s.torque_clamps_board),
                  static_cast<unsigned long long>(s.torque_clamps_host));
    out << buf;
  }
  return out.str();
}

}  // namespace quadfx::hil
