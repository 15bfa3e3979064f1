#pragma once
// Discharged mass as a list of removal events, and what follows from it: the cumulative mass
// M(t), a windowed flow rate Q(t), and a steady flow rate with an uncertainty from block averages.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "talus/core/error.hpp"
#include "talus/core/units.hpp"

namespace talus {

struct steady_rate {
    units::mass_flow_rate rate;
    units::mass_flow_rate uncertainty; ///< standard error of the mean over the blocks
    std::size_t blocks;
};

class mass_flow_log {
public:
    /// Records `mass` leaving at time `t` (times must not decrease).
    void record(double t, double mass) {
        if (!times_.empty() && t < times_.back()) throw simulation_error("mass_flow_log: times must not decrease");
        times_.push_back(t);
        cumulative_.push_back((cumulative_.empty() ? 0.0 : cumulative_.back()) + mass);
    }

    /// Puts back a log saved from times() and cumulative_masses() (a checkpoint), bit for bit,
    /// which replaying record() would not be (it re-adds the masses).
    /// Checkpoints (talus/io/checkpoint.hpp): the events as `<name>.times` and
    /// `<name>.cumulative_masses` in a program's extras. Any store with set/reals serves.
    template <class Extras>
    void checkpoint_save(Extras& out, const std::string& name) const {
        out.set(name + ".times", times_);
        out.set(name + ".cumulative_masses", cumulative_);
    }
    template <class Extras>
    void checkpoint_restore(const Extras& in, const std::string& name) {
        restore(in.reals(name + ".times"), in.reals(name + ".cumulative_masses"));
    }

    void restore(std::vector<double> times, std::vector<double> cumulative) {
        if (times.size() != cumulative.size())
            throw invalid_parameter("mass_flow_log", "mass_flow_log: " + std::to_string(times.size()) + " times and " +
                                                         std::to_string(cumulative.size()) + " cumulative masses");
        for (std::size_t k = 0; k < times.size(); ++k) {
            if (!std::isfinite(times[k]) || !std::isfinite(cumulative[k]) || (k > 0 && times[k] < times[k - 1]))
                throw invalid_parameter("mass_flow_log", "mass_flow_log: event " + std::to_string(k) +
                                                             " is not finite or goes back in time");
        }
        times_ = std::move(times);
        cumulative_ = std::move(cumulative);
    }

    std::size_t events() const { return times_.size(); }
    const std::vector<double>& times() const { return times_; }
    const std::vector<double>& cumulative_masses() const { return cumulative_; }
    units::mass total() const { return units::mass::from_value(cumulative_.empty() ? 0.0 : cumulative_.back()); }

    /// M(t): the mass discharged up to and including time t.
    double mass_until(double t) const {
        const auto it = std::upper_bound(times_.begin(), times_.end(), t);
        return it == times_.begin() ? 0.0 : cumulative_[static_cast<std::size_t>(it - times_.begin()) - 1];
    }

    /// Q(t) = [M(t + w/2) - M(t - w/2)] / w, for each t.
    std::vector<double> windowed_rate(const std::vector<double>& t, double window) const {
        require(window > 0, "window", window, "s", "> 0 s");
        std::vector<double> q(t.size());
        for (std::size_t k = 0; k < t.size(); ++k)
            q[k] = (mass_until(t[k] + window / 2) - mass_until(t[k] - window / 2)) / window;
        return q;
    }

    /// Mean rate over [t0, t1], with the standard error from `blocks` equal sub-windows.
    steady_rate steady(double t0, double t1, std::size_t blocks) const {
        require(t1 > t0, "steady window end", t1, "s", "> start " + detail::to_text(t0) + " s");
        require(blocks >= 2, "blocks", blocks, "", ">= 2");
        const double w = (t1 - t0) / static_cast<double>(blocks);
        double sum = 0, sum2 = 0;
        for (std::size_t b = 0; b < blocks; ++b) {
            const double a = t0 + w * static_cast<double>(b);
            const double q = (mass_until(a + w) - mass_until(a)) / w;
            sum += q;
            sum2 += q * q;
        }
        const double n = static_cast<double>(blocks);
        const double mean = sum / n;
        const double var = std::max(0.0, (sum2 - n * mean * mean) / (n - 1));
        return {units::mass_flow_rate::from_value((mass_until(t1) - mass_until(t0)) / (t1 - t0)),
                units::mass_flow_rate::from_value(std::sqrt(var / n)), blocks};
    }

private:
    std::vector<double> times_;
    std::vector<double> cumulative_;
};

} // namespace talus
