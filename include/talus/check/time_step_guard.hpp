#pragma once
// The time-step guard: a run refuses a time step above a fraction of the smallest particle's
// Rayleigh time. It looks again only when that Rayleigh time has changed (a smaller sphere was
// added), so a running scene pays nothing for it.
#include <limits>
#include <string>

#include "talus/core/error.hpp"

namespace talus::check {

class time_step_guard {
public:
    time_step_guard() = default;
    /// `time_step` as the user asked for it, `used_time_step` as rounded to Real (the one the
    /// message quotes); `max_rayleigh_fraction` in (0, 1].
    time_step_guard(double time_step, double used_time_step, double max_rayleigh_fraction)
        : time_step_(time_step), used_time_step_(used_time_step), fraction_(max_rayleigh_fraction) {}

    /// Throws invalid_parameter("time_step") when the step exceeds the limit for the smallest
    /// Rayleigh time `min_rayleigh_time` (infinite for an empty scene, which always passes).
    void check(double min_rayleigh_time) {
        if (min_rayleigh_time == checked_for_) return;
        if (!(min_rayleigh_time < std::numeric_limits<double>::infinity())) return;
        const double limit = fraction_ * min_rayleigh_time;
        // The step as asked for, not as rounded to Real: a float step of exactly the limit rounds up
        // by up to half an ulp, and that must not refuse it.
        if (time_step_ > limit) {
            throw invalid_parameter("time_step", "time_step = " + detail::to_text(used_time_step_) +
                                                     " s is out of range: expected <= " + detail::to_text(limit) +
                                                     " s, which is " + detail::to_text(fraction_) +
                                                     " x the Rayleigh time " + detail::to_text(min_rayleigh_time) +
                                                     " s of the smallest particle (raise max_rayleigh_fraction to allow more)");
        }
        checked_for_ = min_rayleigh_time;
    }
    /// Forget what was checked: the next check looks again.
    void reset() { checked_for_ = -1; }

private:
    double time_step_ = 0;
    double used_time_step_ = 0;
    double fraction_ = 0.5;
    double checked_for_ = -1; ///< the Rayleigh time last found acceptable
};

} // namespace talus::check
