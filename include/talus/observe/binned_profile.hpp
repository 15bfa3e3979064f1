#pragma once
// A profile of a quantity against one coordinate, averaged over many samples: each bin holds the
// sum and the count of the values that fell in it.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "talus/core/error.hpp"

namespace talus {

class binned_profile {
public:
    binned_profile(double lo, double hi, std::size_t bins) : lo_(lo), hi_(hi), sum_(bins, 0.0), count_(bins, 0) {
        require(hi > lo, "profile upper bound", hi, "m", "> lower bound " + detail::to_text(lo) + " m");
        require(bins > 0, "profile bins", bins, "", ">= 1");
    }

    void add(double x, double value) {
        if (!(x >= lo_ && x < hi_)) return;
        const auto b = static_cast<std::size_t>((x - lo_) / (hi_ - lo_) * static_cast<double>(sum_.size()));
        sum_[std::min(b, sum_.size() - 1)] += value;
        ++count_[std::min(b, sum_.size() - 1)];
    }

    std::size_t bins() const { return sum_.size(); }
    double centre(std::size_t b) const { return lo_ + (static_cast<double>(b) + 0.5) * (hi_ - lo_) / static_cast<double>(sum_.size()); }
    /// The mean in each bin; NaN where the bin received nothing (so plots show a gap, not a false zero).
    std::vector<double> mean() const {
        std::vector<double> m(sum_.size());
        for (std::size_t b = 0; b < m.size(); ++b)
            m[b] = count_[b] ? sum_[b] / static_cast<double>(count_[b]) : std::numeric_limits<double>::quiet_NaN();
        return m;
    }
    const std::vector<std::size_t>& counts() const { return count_; }
    const std::vector<double>& sums() const { return sum_; }

    /// Checkpoints (talus/io/checkpoint.hpp): the sums and counts as `<name>.sums` and
    /// `<name>.counts` in a program's extras. Any store with set/reals/counts serves.
    template <class Extras>
    void checkpoint_save(Extras& out, const std::string& name) const {
        out.set(name + ".sums", sum_);
        out.set(name + ".counts", std::vector<std::uint64_t>(count_.begin(), count_.end()));
    }
    template <class Extras>
    void checkpoint_restore(const Extras& in, const std::string& name) {
        const auto& c = in.counts(name + ".counts");
        restore(in.reals(name + ".sums"), std::vector<std::size_t>(c.begin(), c.end()));
    }

    /// Puts back the sums and counts saved from sums() and counts() (a checkpoint).
    void restore(std::vector<double> sums, std::vector<std::size_t> counts) {
        if (sums.size() != sum_.size() || counts.size() != count_.size())
            throw invalid_parameter("binned_profile", "binned_profile: " + std::to_string(sums.size()) + " sums and " +
                                                          std::to_string(counts.size()) + " counts for " +
                                                          std::to_string(sum_.size()) + " bins");
        sum_ = std::move(sums);
        count_ = std::move(counts);
    }

private:
    double lo_, hi_;
    std::vector<double> sum_;
    std::vector<std::size_t> count_;
};

} // namespace talus
