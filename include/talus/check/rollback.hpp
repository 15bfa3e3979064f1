#pragma once
// Rollback: when a step fails, the state from before that step is put back and handed to a
// callback (the place to write the last good state) before the error propagates. Keeping that
// state costs one copy per step, so it is kept only when a callback is set.
#include <utility>

namespace talus::check {

template <class State>
class rollback {
public:
    bool armed() const { return armed_; }
    void arm(bool on) { armed_ = on; }

    /// Called before each step when armed: copies `s`, reusing the storage of the last copy.
    template <class Copy>
    void save(Copy&& copy_into) {
        if (armed_) copy_into(last_good_);
    }
    const State& last_good() const { return last_good_; }

private:
    bool armed_ = false;
    State last_good_{};
};

} // namespace talus::check
