#pragma once
// The few MPI operations the decomposition needs, on one communicator: reductions that every
// rank gets the same answer from, the all-to-all exchange of byte buffers, and the agreement on
// a failure, so that a problem found on one rank stops every rank with the same message and no
// rank waits for a partner that has already thrown.
#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "talus/core/error.hpp"

namespace talus::mpi {

/// MPI_Init_thread / MPI_Finalize for the lifetime of main's scope (threads: the stages' OpenMP
/// loops make no MPI calls, so MPI_THREAD_FUNNELED is enough).
class environment {
public:
    environment(int& argc, char**& argv) {
        int provided = 0;
        MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    }
    environment(const environment&) = delete;
    environment& operator=(const environment&) = delete;
    ~environment() { MPI_Finalize(); }
};

/// Bytes sent by this rank, counted per kind of message: what docs/scaling.md measures.
struct traffic {
    std::uint64_t forward_bytes = 0;   ///< ghost updates, every step
    std::uint64_t exchange_bytes = 0;  ///< migration and ghost lists, at each rebuild
    std::uint64_t exchanges = 0;
    std::uint64_t migrated = 0;        ///< particles sent to a new owner
    std::uint64_t forwards = 0;
};

class communicator {
public:
    /// The largest message sent at once: MPI counts are ints, so a longer buffer goes as several
    /// messages of at most this many bytes.
    static constexpr std::size_t default_message_limit = std::size_t{1} << 30;

    /// The largest piece of a message that goes at every step (swap_known: the ghost update).
    /// OpenMPI's shared-memory transport (vader) sends up to its eager limit, 4 KB by default, in
    /// one copy, and a longer message by a rendezvous: a handshake and a process_vm_readv system
    /// call. The ghost update of the 3D peer silo on 2 ranks is about 7 KB a step; in pieces of
    /// 4000 bytes the discharge runs 2.4 % faster (docs/scaling.md). Other transports take the
    /// pieces as they are.
    static constexpr std::size_t default_step_piece = 4000;

    /// `message_limit`: the longest single message, in bytes (1 to 2^31 - 1); a test lowers it to
    /// send short buffers in many pieces, the path that a buffer over 2^30 bytes takes.
    /// `step_piece`: the longest piece of a message sent at every step (1 to 2^31 - 1): raise it
    /// to a transport's eager limit.
    explicit communicator(MPI_Comm comm = MPI_COMM_WORLD, std::size_t message_limit = default_message_limit,
                          std::size_t step_piece = default_step_piece)
        : comm_(comm), message_limit_(message_limit), step_piece_(std::min(step_piece, message_limit)) {
        require(message_limit >= 1 && message_limit <= static_cast<std::size_t>(std::numeric_limits<int>::max()),
                "message_limit", static_cast<double>(message_limit), "bytes", "1 to 2^31 - 1");
        require(step_piece >= 1 && step_piece <= static_cast<std::size_t>(std::numeric_limits<int>::max()), "step_piece",
                static_cast<double>(step_piece), "bytes", "1 to 2^31 - 1");
        MPI_Comm_rank(comm_, &rank_);
        MPI_Comm_size(comm_, &size_);
    }
    int rank() const { return rank_; }
    int size() const { return size_; }
    MPI_Comm native() const { return comm_; }
    std::size_t message_limit() const { return message_limit_; }
    /// The longest piece of a message sent at every step: step_piece, or message_limit if lower.
    std::size_t step_piece() const { return step_piece_; }

    /// How many ranks share this rank's node (MPI_COMM_TYPE_SHARED): to divide its cores among them.
    int ranks_on_this_node() const {
        MPI_Comm node;
        MPI_Comm_split_type(comm_, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
        int n = 1;
        MPI_Comm_size(node, &n);
        MPI_Comm_free(&node);
        return n;
    }

    bool any(bool mine) const {
        int in = mine ? 1 : 0, out = 0;
        MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LOR, comm_);
        return out != 0;
    }
    /// Two votes in one reduction: whether any rank says a, and whether any rank says b.
    std::pair<bool, bool> any_of_each(bool a, bool b) const {
        int in[2] = {a ? 1 : 0, b ? 1 : 0}, out[2] = {0, 0};
        MPI_Allreduce(in, out, 2, MPI_INT, MPI_LOR, comm_);
        return {out[0] != 0, out[1] != 0};
    }
    double min(double mine) const { return reduce(mine, MPI_MIN); }
    double max(double mine) const { return reduce(mine, MPI_MAX); }
    std::uint64_t sum(std::uint64_t mine) const {
        std::uint64_t out = 0;
        MPI_Allreduce(&mine, &out, 1, MPI_UINT64_T, MPI_SUM, comm_);
        return out;
    }
    double sum(double mine) const { return reduce(mine, MPI_SUM); }
    /// Element-wise sums of equal-length vectors of counts.
    std::vector<std::uint64_t> sum(const std::vector<std::uint64_t>& mine) const {
        std::vector<std::uint64_t> out(mine.size());
        MPI_Allreduce(mine.data(), out.data(), static_cast<int>(mine.size()), MPI_UINT64_T, MPI_SUM, comm_);
        return out;
    }
    /// Every rank's value, in rank order.
    std::vector<std::uint64_t> gather_all(std::uint64_t mine) const {
        std::vector<std::uint64_t> out(static_cast<std::size_t>(size_));
        MPI_Allgather(&mine, 1, MPI_UINT64_T, out.data(), 1, MPI_UINT64_T, comm_);
        return out;
    }

    // The byte exchanges below agree on every size first (as 64-bit counts) and then move the
    // bytes point to point, in pieces of at most message_limit(): no size is refused on one rank
    // while the others wait for it, and no int count or displacement overflows, whatever the size.

    /// Every rank's bytes on every rank, in rank order.
    std::vector<std::vector<char>> gather_all(const std::vector<char>& mine) const {
        const auto sizes = gather_all(static_cast<std::uint64_t>(mine.size()));
        std::vector<std::vector<char>> in(static_cast<std::size_t>(size_));
        std::vector<MPI_Request> requests;
        for (int r = 0; r < size_; ++r) {
            if (r == rank_) continue;
            in[static_cast<std::size_t>(r)].resize(static_cast<std::size_t>(sizes[static_cast<std::size_t>(r)]));
            post_receive(in[static_cast<std::size_t>(r)], r, tag_gather_all, requests, message_limit_);
        }
        for (int r = 0; r < size_; ++r)
            if (r != rank_) post_send(mine, r, tag_gather_all, requests, message_limit_);
        wait(requests);
        in[static_cast<std::size_t>(rank_)] = mine;
        return in;
    }
    /// Rank 0's value, on every rank.
    double broadcast(double value) const {
        MPI_Bcast(&value, 1, MPI_DOUBLE, 0, comm_);
        return value;
    }

    /// Each rank sends out[r] to rank r and receives what every rank sent it, in rank order.
    std::vector<std::vector<char>> exchange(const std::vector<std::vector<char>>& out) const {
        const auto n = static_cast<std::size_t>(size_);
        std::vector<std::uint64_t> send_sizes(n), receive_sizes(n);
        for (std::size_t r = 0; r < n; ++r) send_sizes[r] = out[r].size();
        MPI_Alltoall(send_sizes.data(), 1, MPI_UINT64_T, receive_sizes.data(), 1, MPI_UINT64_T, comm_);
        std::vector<std::vector<char>> in(n);
        for (std::size_t r = 0; r < n; ++r)
            if (r != static_cast<std::size_t>(rank_)) in[r].resize(static_cast<std::size_t>(receive_sizes[r]));
        swap(out, in, tag_exchange, message_limit_);
        in[static_cast<std::size_t>(rank_)] = out[static_cast<std::size_t>(rank_)];
        return in;
    }

    /// Sends out[r] to each rank r and receives into in[r] from each, where the sizes are known to
    /// both sides (in[r] is sized by the caller): point to point, with the ranks that have
    /// something to send or receive only, and no collective.
    void swap_known(const std::vector<std::vector<char>>& out, std::vector<std::vector<char>>& in) const {
        swap(out, in, tag_swap_known, step_piece_);
    }

    /// Rank 0 receives every rank's bytes, in rank order (the others get nothing).
    std::vector<std::vector<char>> gather_to_root(const std::vector<char>& mine) const {
        const std::uint64_t size = mine.size();
        std::vector<std::uint64_t> sizes(rank_ == 0 ? static_cast<std::size_t>(size_) : 0);
        MPI_Gather(&size, 1, MPI_UINT64_T, sizes.data(), 1, MPI_UINT64_T, 0, comm_);
        std::vector<MPI_Request> requests;
        std::vector<std::vector<char>> in;
        if (rank_ == 0) {
            in.resize(static_cast<std::size_t>(size_));
            in[0] = mine;
            for (int r = 1; r < size_; ++r) {
                in[static_cast<std::size_t>(r)].resize(static_cast<std::size_t>(sizes[static_cast<std::size_t>(r)]));
                post_receive(in[static_cast<std::size_t>(r)], r, tag_gather_to_root, requests, message_limit_);
            }
        } else {
            post_send(mine, 0, tag_gather_to_root, requests, message_limit_);
        }
        wait(requests);
        return in;
    }

    /// Every rank calls this with its own problem, if any; every rank then throws the problem of
    /// the lowest rank that has one (prefixed with that rank), or none throws. `Error` is the
    /// exception type, made from the message.
    template <class Error = simulation_error>
    void agree(const std::optional<std::string>& mine) const {
        if (const auto message = first_problem(mine)) throw Error(*message);
    }
    /// The same for a bad input: every rank throws invalid_parameter naming `parameter`.
    void agree_on_input(const std::string& parameter, const std::optional<std::string>& mine) const {
        if (const auto message = first_problem(mine)) throw invalid_parameter(parameter, *message);
    }

private:
    // One tag per kind of exchange, so that no message of one is taken for another's.
    static constexpr int tag_exchange = 1;
    static constexpr int tag_swap_known = 2;
    static constexpr int tag_gather_all = 3;
    static constexpr int tag_gather_to_root = 4;

    /// Posts in[r] as receives from, and out[r] as sends to, every other rank with bytes to move,
    /// and waits for them all.
    void swap(const std::vector<std::vector<char>>& out, std::vector<std::vector<char>>& in, int tag,
              std::size_t piece) const {
        std::vector<MPI_Request> requests;
        for (std::size_t r = 0; r < in.size(); ++r)
            if (static_cast<int>(r) != rank_) post_receive(in[r], static_cast<int>(r), tag, requests, piece);
        for (std::size_t r = 0; r < out.size(); ++r)
            if (static_cast<int>(r) != rank_) post_send(out[r], static_cast<int>(r), tag, requests, piece);
        wait(requests);
    }

    // A buffer goes as consecutive messages of at most `piece` bytes under one tag; MPI keeps
    // messages between two ranks under one tag in the order they were posted, so the receiving
    // side's pieces line up.
    void post_send(const std::vector<char>& bytes, int to, int tag, std::vector<MPI_Request>& requests,
                   std::size_t piece) const {
        for (std::size_t at = 0; at < bytes.size(); at += piece) {
            const auto count = static_cast<int>(std::min(piece, bytes.size() - at));
            requests.emplace_back();
            MPI_Isend(bytes.data() + at, count, MPI_CHAR, to, tag, comm_, &requests.back());
        }
    }
    void post_receive(std::vector<char>& bytes, int from, int tag, std::vector<MPI_Request>& requests,
                      std::size_t piece) const {
        for (std::size_t at = 0; at < bytes.size(); at += piece) {
            const auto count = static_cast<int>(std::min(piece, bytes.size() - at));
            requests.emplace_back();
            MPI_Irecv(bytes.data() + at, count, MPI_CHAR, from, tag, comm_, &requests.back());
        }
    }
    static void wait(std::vector<MPI_Request>& requests) {
        MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
    }

    /// The problem of the lowest rank that has one, prefixed with that rank, on every rank.
    std::optional<std::string> first_problem(const std::optional<std::string>& mine) const {
        const int has = mine ? rank_ : size_;
        int first = size_;
        MPI_Allreduce(&has, &first, 1, MPI_INT, MPI_MIN, comm_);
        if (first == size_) return std::nullopt;
        // A message is a sentence or two: it is cut rather than overflow an int count.
        const std::size_t longest = 1 << 20;
        std::uint64_t length = rank_ == first ? std::min(mine->size(), longest) : 0;
        MPI_Bcast(&length, 1, MPI_UINT64_T, first, comm_);
        std::string message = rank_ == first ? mine->substr(0, length) : std::string(length, ' ');
        MPI_Bcast(message.data(), static_cast<int>(length), MPI_CHAR, first, comm_);
        return "rank " + std::to_string(first) + " of " + std::to_string(size_) + ": " + message;
    }

    double reduce(double mine, MPI_Op op) const {
        double out = 0;
        MPI_Allreduce(&mine, &out, 1, MPI_DOUBLE, op, comm_);
        return out;
    }

    MPI_Comm comm_;
    std::size_t message_limit_ = default_message_limit;
    std::size_t step_piece_ = default_step_piece;
    int rank_ = 0;
    int size_ = 1;
};

/// Appends a value's bytes to a buffer, and reads them back in order: for the particle fields
/// and histories, which are scalars and fixed-size Eigen vectors (plain arrays of Reals that
/// Eigen does not declare trivially copyable, but which are copied bytewise safely).
template <class T>
void put(std::vector<char>& out, const T& value) {
    static_assert(std::is_trivially_destructible_v<T> && std::is_standard_layout_v<T>);
    const auto at = out.size();
    out.resize(at + sizeof(T));
    std::memcpy(out.data() + at, static_cast<const void*>(&value), sizeof(T));
}
struct reader {
    const std::vector<char>& in;
    std::size_t at = 0;
    template <class T>
    T get() {
        static_assert(std::is_trivially_destructible_v<T> && std::is_standard_layout_v<T>);
        T value;
        std::memcpy(static_cast<void*>(&value), in.data() + at, sizeof(T));
        at += sizeof(T);
        return value;
    }
    bool done() const { return at >= in.size(); }
};

} // namespace talus::mpi
