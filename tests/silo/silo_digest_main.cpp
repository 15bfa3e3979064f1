// Built without OpenMP (tests/CMakeLists.txt): writes the digest of the thread-identity silo run,
// which test_threads compares with its own runs on 1 to 4 threads.
#include <fstream>
#include <iostream>

#include "thread_digest.hpp"

int main(int argc, char** argv) {
    if (argc != 3) {
        std::cerr << "usage: silo_digest_serial DISCHARGE_STEPS OUTPUT_FILE\n";
        return 2;
    }
    static_assert(!talus::execution::openmp(), "this program must be built without OpenMP");
    const auto steps = std::stoull(argv[1]);
    const silo_digest::outcome o = silo_digest::run(1, 1, steps);
    std::ofstream out(argv[2]);
    out << o.digest << "\n";
    std::cout << "digest " << o.digest << " after " << o.steps << " steps, " << o.builds << " builds, " << o.removed
              << " removed, " << o.recycled << " recycled, " << o.particles << " particles\n";
    return out ? 0 : 1;
}
