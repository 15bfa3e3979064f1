// The domain decomposition (talus/mpi/), run under mpirun on 1, 2 and 3 ranks (tests/CMakeLists.txt):
// a frictional bed that falls into a cup, collides, settles and is sorted in space gives on every
// rank count the serial run's state bit for bit (every field of every particle, in the serial
// order, and every contact's history), through migrations, rebalancing and rebuilds. Bad input
// (too many ranks for the extent, settings that differ between ranks) stops every rank with the
// same message.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "support/falling_bed.hpp"

using namespace talus;
using namespace talus::literals;
using namespace talus::testing;

TEST_CASE("a falling, settling, sorted frictional bed on P fixed slabs is the serial run bit for bit") {
    mpi::communicator comm;
    sim_t serial = make_bed();
    REQUIRE(serial.particle_count() == 150);
    mpi::distributed<sim_t> split(make_bed(), comm, along_z(0));
    const std::uint64_t steps = 6000; // 30 ms: the beads fall up to 4.4 mm and the first land
    serial.run_steps(steps);
    split.run_steps(steps);
    CHECK(split.particle_count() == 150);
    const auto whole = split.gather();
    const auto sent = split.sent();
    MESSAGE("rank " << comm.rank() << " of " << comm.size() << ": owns " << split.owned_count() << ", ghosts "
                    << split.ghost_count() << "; " << sent.exchanges << " exchanges, " << sent.migrated
                    << " migrated, " << sent.exchange_bytes
                    << " bytes exchanged, " << sent.forward_bytes << " bytes of ghost updates");
    CHECK(serial.stages().sorts() > 0);
    if (comm.size() > 1) {
        CHECK(sent.forward_bytes > 0);
        CHECK(comm.sum(sent.migrated) > 10); // beads crossed the planes, with their history
    }
    if (comm.rank() == 0) {
        REQUIRE(whole.has_value());
        std::string why;
        CHECK_MESSAGE(same_bits(*whole, serial.run_state(), why), why);
    } else {
        CHECK(!whole.has_value());
    }
}

TEST_CASE("a rank lists no contact that only its ghosts take part in: no ghost pair, no ghost's wall") {
    mpi::communicator comm;
    mpi::distributed<sim_t> split(make_bed(), comm, along_z(1));
    split.run_steps(6000); // landed: ghosts touch each other, the cup's walls and owned beads
    const auto& s = split.scene().run_state();
    std::size_t with_ghost = 0;
    for (std::size_t i = 0; i < s.pairs.particle_count(); ++i)
        for (const std::uint32_t j : s.pairs.row(i)) {
            CHECK((split.owns(i) || split.owns(j)));
            with_ghost += !split.owns(i) || !split.owns(j);
        }
    for (std::size_t i = 0; i < s.wall_contacts.particle_count(); ++i)
        if (!split.owns(i)) CHECK(s.wall_contacts.row(i).empty());
    CHECK(s.pairs.particle_count() == s.particles.size());
    CHECK(s.wall_contacts.particle_count() == s.particles.size());
    CHECK(s.pair_history.size() == s.pairs.size());
    CHECK(s.wall_history.size() == s.wall_contacts.size());
    // The ghosts' pairs with owned beads stay: the rank needs their forces.
    if (comm.size() > 1) CHECK(comm.sum(static_cast<std::uint64_t>(with_ghost)) > 0);
}

TEST_CASE("the balancer gives each slab its share of the particles, to the particle, at the hand-over and at each rebuild") {
    mpi::communicator comm;
    mpi::distributed<sim_t> split(make_bed(), comm, along_z(1));
    const auto r = static_cast<std::uint64_t>(comm.rank()), p = static_cast<std::uint64_t>(comm.size());
    auto share = [&](std::uint64_t n) {
        return static_cast<std::uint64_t>(std::llround(static_cast<double>(n) * static_cast<double>(r + 1) / static_cast<double>(p))) -
               static_cast<std::uint64_t>(std::llround(static_cast<double>(n) * static_cast<double>(r) / static_cast<double>(p)));
    };
    CHECK(split.owned_count() == share(150));
    // 15 ms: the beads are still falling, spread over more than the slabs' minimum thickness, so
    // no plane is pushed off its count; each rebuild re-places the planes and migrates.
    split.run_steps(3000);
    const auto& planes = split.subdomains().planes();
    for (std::size_t k = 0; k + 1 < planes.size(); ++k) REQUIRE(planes[k + 1] - planes[k] > 2e-3);
    CHECK(split.sent().exchanges > 10);
    CHECK(split.owned_count() == share(150));
}

TEST_CASE("a run handed over after a serial start continues on P ranks as the serial run does, bit for bit") {
    mpi::communicator comm;
    sim_t serial = make_bed();
    serial.run_steps(12000); // landed: contacts with loaded tangential springs, pair and wall
    sim_t copy = serial;
    std::size_t springs = 0;
    for (const auto& h : serial.run_state().pair_history) springs += h != vec<double, 3>::Zero();
    MESSAGE(springs << " loaded pair springs at the hand-over");
    CHECK(springs > 20);
    mpi::distributed<sim_t> split(std::move(copy), comm, along_z());
    serial.run_steps(3000);
    split.run_steps(3000);
    std::string why;
    CHECK_MESSAGE(gathers_to(split, serial, why), why);
}

TEST_CASE("removal and insertion between steps (a recycling outlet) on P ranks is the serial run bit for bit") {
    mpi::communicator comm;
    sim_t serial = make_bed();
    serial.run_steps(12000); // landed
    mpi::distributed<sim_t> split(sim_t(serial), comm, along_z());
    // Every 1000 steps the beads below 1.5 mm leave, and as many come back above the bed, at
    // rest, eight to a ring, each ring higher: the same spheres for the serial run and every rank.
    auto recycled = [](std::uint64_t k) {
        const double angle = 0.25 * std::numbers::pi * static_cast<double>(k % 8);
        const double z = 12.0e-3 + 1.2e-3 * static_cast<double>(k / 8);
        return sim_t::sphere{{units::length::from_value(2.5e-3 * std::cos(angle)), units::length::from_value(2.5e-3 * std::sin(angle)),
                              units::length::from_value(z)},
                             0.45_mm};
    };
    std::uint64_t removed = 0, returned = 0;
    for (int round = 0; round < 8; ++round) {
        serial.run_steps(1000);
        split.run_steps(1000);
        const auto z = [](const auto& store, std::size_t i) { return store.template get<field::position>()[i][2] < 1.5e-3; };
        const std::size_t out = serial.remove_if([&](std::size_t i) { return z(serial.particles(), i); });
        CHECK(split.remove_if(z) == out);
        removed += out;
        for (std::size_t k = 0; k < out; ++k, ++returned) {
            serial.add_sphere(recycled(returned));
            split.add_sphere(recycled(returned));
        }
    }
    serial.run_steps(500);
    split.run_steps(500);
    MESSAGE(removed << " beads removed and put back");
    CHECK(removed > 20);
    // Larger than every bead at the hand-over: the ghost shell would be too thin for it.
    CHECK_THROWS_WITH_AS(split.add_sphere({{0.0_m, 0.0_m, 20.0_mm}, 0.6_mm}),
                         doctest::Contains("sphere.radius = 0.0006 m is out of range: expected <= 0.00049969 m, the largest radius when the run was distributed"), invalid_parameter);
    CHECK(split.particle_count() == serial.particle_count());
    std::string why;
    CHECK_MESSAGE(gathers_to(split, serial, why), why);
}

TEST_CASE("insertion on P ranks draws the serial run's spheres; the placement check refuses an overlap on every rank") {
    mpi::communicator comm;
    sim_t serial = make_bed();
    serial.run_steps(12000); // landed
    mpi::distributed<sim_t> split(sim_t(serial), comm, along_z());
    // The box reaches into the bed: candidates that overlap a bead are refused by the rank that
    // holds the bead, and every rank must refuse them alike to draw the serial run's next ones.
    const insertion_box<3> box{{-2.8_mm, -2.8_mm, 0.5_mm}, {2.8_mm, 2.8_mm, 5.0_mm}};
    auto outside = [](const std::array<double, 3>& x, double r) { return std::hypot(x[0], x[1]) + r > 3.9e-3; };
    std::mt19937_64 serial_rng(11), split_rng(11);
    const auto by_serial = insert_random_sequential(serial, box, 0.4_mm, 0.45_mm, 30, serial_rng, outside, 20000);
    const auto by_split = insert_random_sequential(split, box, 0.4_mm, 0.45_mm, 30, split_rng, outside, 20000);
    CHECK(by_split.inserted == by_serial.inserted);
    CHECK(by_split.attempts == by_serial.attempts);
    MESSAGE(by_serial.inserted << " spheres placed in " << by_serial.attempts << " attempts");
    CHECK(by_serial.inserted > 10);
    CHECK(by_serial.attempts > 2 * by_serial.inserted); // over half the candidates were refused
    CHECK(split.particle_count() == serial.particle_count());
    serial.run_steps(2000);
    split.run_steps(2000);
    std::string why;
    CHECK_MESSAGE(gathers_to(split, serial, why), why);
    // A sphere on top of a bead: refused on every rank, whichever holds it.
    split.add_sphere({serial.position(0), 0.45_mm});
    CHECK_THROWS_WITH_AS(split.check_placement(), doctest::Contains("initial overlap"), invalid_parameter);
}

TEST_CASE("MPI and threads together: P ranks of two threads each are the serial run of one thread, bit for bit") {
    mpi::communicator comm;
    sim_t serial = make_bed();
    auto threaded = bed_settings();
    threaded.threads = 2;
    sim_t scene = make_bed(threaded);
    // Every loop on the threaded path, even over this rank's few particles.
    scene.stages().set_min_parallel_items(1);
    mpi::distributed<sim_t> split(std::move(scene), comm, along_z());
    CHECK(split.scene().threads() == 2);
    serial.run_steps(3000);
    split.run_steps(3000);
    std::string why;
    CHECK_MESSAGE(gathers_to(split, serial, why), why);
}

TEST_CASE("more ranks than the extent holds slabs of the ghost width: the same error on every rank") {
    mpi::communicator comm;
    if (comm.size() == 1) return; // one rank needs no slab of any thickness
    // The ghost width is 2 r_max + skin = 1.2 mm: 2 mm holds one slab.
    CHECK_THROWS_WITH_AS(mpi::distributed<sim_t>(make_bed(), comm, {2, 0.0_mm, 2.0_mm, 1}),
                         doctest::Contains("ranks cannot split the domain's 0.002 m along the decomposed axis into slabs at least"),
                         simulation_error);
}

TEST_CASE("settings that differ between ranks: the same error on every rank, naming the setting") {
    mpi::communicator comm;
    if (comm.size() == 1) return;
    auto s = bed_settings();
    if (comm.rank() == 1) s.time_step = 4.0_us;
    CHECK_THROWS_WITH_AS(mpi::distributed<sim_t>(make_bed(s), comm, along_z()),
                         doctest::Contains("mismatched settings across ranks: time_step is 5e-06 on rank 0 and 4e-06 on rank 1"),
                         simulation_error);
    // Pieces of different sizes on the two sides of a message would not line up.
    const mpi::communicator uneven(MPI_COMM_WORLD, mpi::communicator::default_message_limit,
                                   comm.rank() == 1 ? 1000 : mpi::communicator::default_step_piece);
    CHECK_THROWS_WITH_AS(mpi::distributed<sim_t>(make_bed(), uneven, along_z()),
                         doctest::Contains("mismatched settings across ranks: the communicator's step_piece is 1000 bytes on "
                                           "some rank and 4000 on another"),
                         simulation_error);
}

int main(int argc, char** argv) {
    mpi::environment env(argc, argv);
    doctest::Context context(argc, argv);
    return context.run();
}

namespace {

/// The falling bed under a lid (a moving plane, at rest) whose motion function throws on one rank
/// only, from `fail_from` on: a user's function that fails where the others do not. It runs in the
/// stage that moves the walls, before the ghosts go out and before the rebuild vote.
using lid_sim = simulation<dim<3>, double, hertz_mindlin, verlet_list<cell_list>, velocity_verlet,
                           boundary_set<plane, cylinder, moving_plane>, gravity>;

lid_sim make_lidded_bed(int failing_rank, double fail_from) {
    auto settings = testing::bead_settings<lid_sim>(5.0_us, 0.2_mm);
    settings.threads = 1;
    lid_sim sim(settings, gravity{});
    testing::add_cup(sim);
    wall_motion<3> motion;
    motion.velocity = [failing_rank, fail_from](double t) {
        int rank = 0;
        MPI_Comm_rank(MPI_COMM_WORLD, &rank);
        if (rank == failing_rank && t >= fail_from) throw std::runtime_error("the lid's velocity cannot be evaluated");
        return vec<double, 3>::Zero();
    };
    sim.add_wall(moving_plane<double, 3>(plane<double, 3>::through({0.0_m, 0.0_m, 14.0_mm}, {0, 0, -1}), std::move(motion)),
                 material::rigid(), {0.8, 0.3});
    testing::insert_beads(sim);
    return sim;
}

} // namespace

TEST_CASE("a stage that throws on one rank only, before the ghosts go out, stops every rank with its message") {
    mpi::communicator comm;
    const int failing = comm.size() - 1;
    const double fail_from = 100.25 * 5e-6; // within the 101st step (its wall motion is taken at mid-step)
    mpi::distributed<lid_sim> split(make_lidded_bed(failing, fail_from), comm, along_z());
    split.run_steps(50);
    const std::string expected = "rank " + std::to_string(failing) + " of " + std::to_string(comm.size()) +
                                 ": step 101: the lid's velocity cannot be evaluated";
    CHECK_THROWS_WITH_AS(split.run_steps(200), doctest::Contains(expected.c_str()), simulation_error);
}

TEST_CASE("a removal predicate that throws on one rank only stops every rank, and no rank removes a particle") {
    mpi::communicator comm;
    mpi::distributed<sim_t> split(make_bed(), comm, along_z());
    split.run_steps(20);
    const int failing = comm.size() - 1;
    CHECK_THROWS_WITH_AS(split.remove_if([&](const auto&, std::size_t) -> bool {
        if (comm.rank() == failing) throw std::runtime_error("the outlet test failed");
        return true;
    }),
                         doctest::Contains("remove_if: the outlet test failed"), simulation_error);
    CHECK(split.particle_count() == 150);
    CHECK(comm.sum(static_cast<std::uint64_t>(split.owned_count())) == 150);
    split.run_steps(20); // and the run goes on
    CHECK(split.particle_count() == 150);
}

TEST_CASE("history_table: the first value under a key is kept, misses are misses, and it grows past its reservation") {
    mpi::history_table<double> table;
    CHECK(table.find(1, 2) == nullptr); // empty, with no slots yet
    table.reserve(4);
    // Sequential ids, as particles have them: every key must come back, none must collide into another's.
    for (std::uint64_t a = 0; a < 300; ++a)
        for (std::uint64_t b = a + 1; b < a + 4; ++b) table.insert(a, b, static_cast<double>(1000 * a + b));
    table.insert(7, 8, -1.0); // already there: kept as it was
    REQUIRE(table.size() == 900);
    for (std::uint64_t a = 0; a < 300; ++a)
        for (std::uint64_t b = a + 1; b < a + 4; ++b) {
            const double* v = table.find(a, b);
            REQUIRE(v != nullptr);
            CHECK(*v == static_cast<double>(1000 * a + b));
            CHECK(table.find(b, a) == nullptr); // a key is ordered
        }
    CHECK(table.find(300, 301) == nullptr);
    CHECK(table.entries().front().a == 0);
    CHECK(table.entries().back().a == 299); // insertion order
    table.clear();
    CHECK(table.size() == 0);
    CHECK(table.find(0, 1) == nullptr);
}
