// What a log must not hold for identification, checked before any fit: the rig left the
// model's domain during the run, and a fit of it would fail or mislead (a cost that is not
// finite, or parameters bent to explain the condition). Each condition is named with its column
// and the log time where it starts:
//   cavitation      a chamber pressure (pc, or pa / pb) below 0 Pa gauge (or the tank pressure,
//                   if lower) by more than 4 of its noise sigmas, for at least 5 rows;
//   above supply    a chamber pressure above the supply (the ps column, else the plant's
//                   nominal supply) by more than 4 sigmas of the two noises, for 5 rows;
//   end stop        x - L within 4 noise sigmas of the retracted stop (the cushion) or of the
//                   stroke, or past either, for 5 rows;
//   limit cycle     in the log's last quarter (at least 0.5 s), the command swings from one
//                   spool limit to the other (|u| >= 95 % of valve.spool_limit) at least 6
//                   times and still at the end: a loop oscillating on saturation (dated from
//                   the first swing of the unbroken chain).
// A limit cycle that never saturates the command is not detected (it usually cavitates first).
#pragma once

#include <optional>
#include <string>

#include "core/log_data.h"
#include "hydtune/plant.h"

namespace hydtune {

struct LogCondition {
  std::string condition;  // "cavitates", "exceeds the supply", "hits an end stop", ...
  std::string column;     // the column it is seen in: "pc", "pa", "x", "u"
  double t = 0.0;         // log time where it starts [s]
  std::string detail;     // the rest of the sentence: thresholds, extreme value, duration
  std::string also;       // the later conditions of the same log, in a list ("" if none)
};

// The earliest condition in `log`, if any (the checks above), with the later ones in `also`.
std::optional<LogCondition> FindLogCondition(const LogData& log, const PlantParams<double>& plant);

// InputError (exit 2) naming the log's path, the condition, its column and time, when `log` has
// one; what to do about it in the message.
void CheckLogConditions(const LogData& log, const PlantParams<double>& plant);

}  // namespace hydtune
