// Threads give bit-identical runs: the silo with friction and contact history, through fill,
// settling and a discharge with neighbour rebuilds, spatial sorts, removal and recycling, ends in exactly the same
// state (every field, list and history byte) on 1, 2, 3 and 4 threads (4 oversubscribes the two
// cores of the CI machine, which is fine), and the same as a build without OpenMP.
#include <doctest/doctest.h>

#include <cstdlib>
#include <fstream>

#include "thread_digest.hpp"

namespace {
constexpr std::uint64_t discharge_steps = 2500;
}

TEST_CASE("silo: 1, 2, 3 and 4 threads end in the same state, bit for bit, and so does a build without OpenMP") {
    REQUIRE(talus::execution::openmp());
    const silo_digest::outcome one = silo_digest::run(1, 1, discharge_steps);
    MESSAGE("1 thread: digest " << one.digest << ", " << one.steps << " steps, " << one.builds << " list builds, "
                                << one.removed << " removed, " << one.recycled << " recycled, " << one.sorts
                                << " sorts, " << one.particles << " particles, " << one.pairs << " pairs");
    // The run exercises what the test claims: rebuilds, spatial sorts, removal and recycling.
    CHECK(one.sorts > 2);
    CHECK(one.steps > discharge_steps);
    CHECK(one.builds > 20);
    CHECK(one.removed > 10);
    CHECK(one.recycled > 10);
    for (int threads : {2, 3, 4}) {
        const silo_digest::outcome many = silo_digest::run(threads, 1, discharge_steps);
        CHECK_MESSAGE(many.digest == one.digest, threads, " threads: digest ", many.digest, " != ", one.digest);
        CHECK(many.steps == one.steps);
        CHECK(many.removed == one.removed);
    }
    // The production threshold (loops under 512 items inline) mixes both paths in one run.
    CHECK(silo_digest::run(2, 512, discharge_steps).digest == one.digest);

    const char* serial = std::getenv("TALUS_SERIAL_DIGEST");
    REQUIRE_MESSAGE(serial != nullptr, "TALUS_SERIAL_DIGEST names the digest written by silo_digest_serial");
    std::ifstream in(serial);
    std::string without_openmp;
    in >> without_openmp;
    CHECK_MESSAGE(without_openmp == one.digest, "without OpenMP: ", without_openmp, " with: ", one.digest);
}
