// talus::mpi::communicator's byte exchanges, run under mpirun on 1, 2 and 3 ranks
// (tests/CMakeLists.txt). A buffer longer than the message limit goes as several messages; the
// limit is 2^30 bytes in a run and a few bytes here, so that short buffers take the path a
// checkpoint of tens of millions of particles takes. Every byte must arrive, in order, from the
// right rank, for sizes that differ between ranks and include empty buffers.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cstdint>
#include <vector>

#include "talus/mpi/communicator.hpp"

using namespace talus;

namespace {

/// The bytes rank `from` sends to rank `to`: a length that depends on both (0 for some pairs)
/// and contents that say who sent them and where each byte stood.
std::vector<char> payload(int from, int to, std::size_t scale) {
    const std::size_t length = ((static_cast<std::size_t>(from) * 7 + static_cast<std::size_t>(to) * 3) % 5) * scale;
    std::vector<char> out(length);
    for (std::size_t k = 0; k < length; ++k) out[k] = static_cast<char>((from * 31 + to * 17 + static_cast<int>(k)) % 251);
    return out;
}

} // namespace

TEST_CASE("exchange, swap_known, gather_all and gather_to_root deliver every byte when buffers exceed the message limit") {
    for (const std::size_t limit : {std::size_t{1}, std::size_t{3}, std::size_t{64}, mpi::communicator::default_message_limit}) {
        CAPTURE(limit);
        const mpi::communicator comm(MPI_COMM_WORLD, limit);
        CHECK(comm.message_limit() == limit);
        const int me = comm.rank(), n = comm.size();
        const std::size_t scale = 13; // buffers of 0 to 52 bytes: up to 52 messages at a limit of 1
        std::vector<std::vector<char>> out;
        for (int to = 0; to < n; ++to) out.push_back(payload(me, to, scale));

        const auto in = comm.exchange(out);
        REQUIRE(in.size() == static_cast<std::size_t>(n));
        for (int from = 0; from < n; ++from) CHECK(in[static_cast<std::size_t>(from)] == payload(from, me, scale));

        std::vector<std::vector<char>> known(static_cast<std::size_t>(n));
        for (int from = 0; from < n; ++from)
            if (from != me) known[static_cast<std::size_t>(from)].resize(payload(from, me, scale).size());
        comm.swap_known(out, known);
        for (int from = 0; from < n; ++from)
            if (from != me) CHECK(known[static_cast<std::size_t>(from)] == payload(from, me, scale));

        const auto everyone = comm.gather_all(payload(me, 0, scale * 2));
        REQUIRE(everyone.size() == static_cast<std::size_t>(n));
        for (int from = 0; from < n; ++from) CHECK(everyone[static_cast<std::size_t>(from)] == payload(from, 0, scale * 2));

        const auto at_root = comm.gather_to_root(payload(me, 1, scale));
        if (me == 0) {
            REQUIRE(at_root.size() == static_cast<std::size_t>(n));
            for (int from = 0; from < n; ++from) CHECK(at_root[static_cast<std::size_t>(from)] == payload(from, 1, scale));
        } else {
            CHECK(at_root.empty());
        }
    }
}

TEST_CASE("swap_known, the ghost update, goes in pieces of at most step_piece bytes and delivers every byte") {
    for (const std::size_t piece : {std::size_t{1}, std::size_t{5}, mpi::communicator::default_step_piece}) {
        CAPTURE(piece);
        const mpi::communicator comm(MPI_COMM_WORLD, mpi::communicator::default_message_limit, piece);
        CHECK(comm.step_piece() == piece);
        const int me = comm.rank(), n = comm.size();
        const std::size_t scale = 11;
        std::vector<std::vector<char>> out, known(static_cast<std::size_t>(n));
        for (int to = 0; to < n; ++to) out.push_back(payload(me, to, scale));
        for (int from = 0; from < n; ++from)
            if (from != me) known[static_cast<std::size_t>(from)].resize(payload(from, me, scale).size());
        comm.swap_known(out, known);
        for (int from = 0; from < n; ++from)
            if (from != me) CHECK(known[static_cast<std::size_t>(from)] == payload(from, me, scale));
    }
    // A message limit below the piece caps it.
    CHECK(mpi::communicator(MPI_COMM_WORLD, 3, 4000).step_piece() == 3);
    CHECK(mpi::communicator().step_piece() == mpi::communicator::default_step_piece);
}

TEST_CASE("a message limit or step piece outside 1 to 2^31 - 1 bytes is refused, naming it") {
    CHECK_THROWS_WITH_AS(mpi::communicator(MPI_COMM_WORLD, 0), doctest::Contains("message_limit"), invalid_parameter);
    CHECK_THROWS_WITH_AS(mpi::communicator(MPI_COMM_WORLD, std::size_t{1} << 31), doctest::Contains("1 to 2^31 - 1"),
                         invalid_parameter);
    CHECK_THROWS_WITH_AS(mpi::communicator(MPI_COMM_WORLD, 64, 0), doctest::Contains("step_piece"), invalid_parameter);
    CHECK_THROWS_WITH_AS(mpi::communicator(MPI_COMM_WORLD, 64, std::size_t{1} << 31), doctest::Contains("step_piece"),
                         invalid_parameter);
}

TEST_CASE("two votes in one reduction: each is any rank's") {
    const mpi::communicator comm;
    const auto [a, b] = comm.any_of_each(comm.rank() == comm.size() - 1, false);
    CHECK(a);
    CHECK(!b);
    const auto [c, d] = comm.any_of_each(false, comm.rank() == 0);
    CHECK(!c);
    CHECK(d);
}

int main(int argc, char** argv) {
    mpi::environment env(argc, argv);
    doctest::Context context(argc, argv);
    return context.run();
}
