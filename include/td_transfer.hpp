// td_transfer.hpp: a header-only C++17 RAII wrapper over the C API in td_transfer.h.
//
// Error handling: every wrapper call that can fail throws tdt::Error (derived from
// std::runtime_error) carrying the tdt_status code (Error::status()) and, as what(), the
// library's last-error text. Nothing else is thrown except std::bad_alloc from the
// std::vector / std::string the wrapper allocates. Destructors never throw.
//
// Ownership: Agent, Source, Transfer, MountainCar, Keepaway and KeepawayTransfer own one
// handle each; they are movable and not copyable, and free their handle in the destructor. A moved-from object
// holds no handle; calling a method on it throws tdt::Error with TDT_STATUS_NULL_POINTER.
//
// Threads: a handle must be used by one thread at a time; distinct handles are
// independent.
//
// Link with -ltd_transfer (see ffi/README.md).
#ifndef TD_TRANSFER_HPP
#define TD_TRANSFER_HPP

#include "td_transfer.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace tdt {

/// The fixed description of a status code.
inline std::string status_message(tdt_status status) {
    char buf[TDT_MESSAGE_MAX];
    size_t len = 0;
    if (tdt_status_message(static_cast<uint32_t>(status), buf, sizeof buf, &len) !=
        TDT_STATUS_OK) {
        return "unknown status";
    }
    return std::string(buf, len);
}

/// The text of the last error on this thread.
inline std::string last_error_message() {
    char buf[TDT_MESSAGE_MAX];
    size_t len = 0;
    if (tdt_last_error_message(buf, sizeof buf, &len) != TDT_STATUS_OK) {
        return std::string();
    }
    return std::string(buf, len);
}

/// A failed library call: its status and the library's error text.
class Error : public std::runtime_error {
  public:
    Error(tdt_status status, const std::string &message)
        : std::runtime_error(message), status_(status) {}
    /// The status the C function returned.
    tdt_status status() const noexcept { return status_; }

  private:
    tdt_status status_;
};

/// Throws tdt::Error unless `status` is TDT_STATUS_OK.
inline void check(tdt_status status) {
    if (status != TDT_STATUS_OK) {
        std::string text = last_error_message();
        if (text.empty()) {
            text = status_message(status);
        }
        throw Error(status, text);
    }
}

namespace detail {
template <typename T, void (*Free)(T *)> struct Deleter {
    void operator()(T *p) const noexcept { Free(p); }
};
template <typename T, void (*Free)(T *)> using Handle = std::unique_ptr<T, Deleter<T, Free>>;
} // namespace detail

/// The learner's features for `floats` (already in tile units): for every action `a` the
/// `num_tilings` hashed tile indices with the int `a` (tdt_action_tiles_hashed).
inline std::vector<uint32_t> action_tiles_hashed(uint32_t hash_bits, uint32_t num_tilings,
                                                 const std::vector<double> &floats,
                                                 uint32_t num_actions) {
    std::vector<uint32_t> out(static_cast<size_t>(num_actions) * num_tilings);
    check(tdt_action_tiles_hashed(hash_bits, num_tilings, floats.data(), floats.size(),
                                  num_actions, out.data(), out.size()));
    return out;
}

/// One index per tiling (tdt_tiles_hashed).
inline std::vector<uint32_t> tiles_hashed(uint32_t hash_bits, uint32_t num_tilings,
                                          const std::vector<double> &floats,
                                          const std::vector<int64_t> &ints) {
    std::vector<uint32_t> out(num_tilings);
    check(tdt_tiles_hashed(hash_bits, num_tilings, floats.data(), floats.size(), ints.data(),
                           ints.size(), out.data(), out.size()));
    return out;
}

/// The coordinate vector of one tiling (tdt_tiling_coordinates).
inline std::vector<int64_t> tiling_coordinates(uint32_t num_tilings, uint32_t tiling,
                                               const std::vector<double> &floats,
                                               const std::vector<int64_t> &ints) {
    std::array<int64_t, TDT_MAX_COORDINATES> buf{};
    size_t len = 0;
    check(tdt_tiling_coordinates(num_tilings, tiling, floats.data(), floats.size(), ints.data(),
                                 ints.size(), buf.data(), buf.size(), &len));
    return std::vector<int64_t>(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(len));
}

/// The tile coder a snapshot records: layout (TDT_LAYOUT_*), tilings and one tile width
/// per state variable.
struct TileCoder {
    uint32_t layout;
    uint32_t num_tilings;
    std::vector<double> tile_widths;
};

/// A Sarsa(lambda) agent (tdt_agent).
class Agent {
  public:
    /// The paper's Mountain Car settings (tdt_sarsa_config_init).
    static tdt_sarsa_config defaults(uint32_t num_actions, uint32_t tiles_per_action) {
        tdt_sarsa_config c{};
        check(tdt_sarsa_config_init(num_actions, tiles_per_action, &c));
        return c;
    }

    explicit Agent(const tdt_sarsa_config &config) : actions_(config.num_actions) {
        tdt_agent *p = nullptr;
        check(tdt_agent_new(&config, &p));
        handle_.reset(p);
    }

    /// Starts an episode; returns the action to execute. `offsets` may be empty (none).
    uint32_t start_episode(const std::vector<uint32_t> &features,
                           const std::vector<double> &offsets = {}) {
        uint32_t action = 0;
        check(tdt_agent_start_episode(handle_.get(), features.data(), features.size(),
                                      offsets_ptr(offsets), offsets.size(), &action));
        return action;
    }

    /// Learns from `reward` over `duration` steps; returns the next action.
    uint32_t step(double reward, const std::vector<uint32_t> &features,
                  const std::vector<double> &offsets = {}, uint32_t duration = 1) {
        uint32_t action = 0;
        check(tdt_agent_step(handle_.get(), reward, duration, features.data(), features.size(),
                             offsets_ptr(offsets), offsets.size(), &action));
        return action;
    }

    /// Ends the episode in a terminal state.
    void end_episode(double reward) { check(tdt_agent_end_episode(handle_.get(), reward)); }

    /// Records, or stops recording, the tiles of the actions taken while learning
    /// (tdt_agent_record_visits); saves then carry the visit map (snapshot version 2).
    void record_visits(bool on) { check(tdt_agent_record_visits(handle_.get(), on)); }

    /// Ends the episode at a time limit (bootstraps from `features`).
    void truncate_episode(double reward, const std::vector<uint32_t> &features,
                          const std::vector<double> &offsets = {}, uint32_t duration = 1) {
        check(tdt_agent_truncate_episode(handle_.get(), reward, duration, features.data(),
                                         features.size(), offsets_ptr(offsets),
                                         offsets.size()));
    }

    /// Q(s, a) + offset_a for every action.
    std::vector<double> q_values(const std::vector<uint32_t> &features,
                                 const std::vector<double> &offsets = {}) const {
        std::vector<double> q(actions_);
        check(tdt_agent_q_values(handle_.get(), features.data(), features.size(),
                                 offsets_ptr(offsets), offsets.size(), q.data(), q.size()));
        return q;
    }

    /// The current exploration rate.
    double epsilon() const {
        double e = 0.0;
        check(tdt_agent_epsilon(handle_.get(), &e));
        return e;
    }

    /// Sets the exploration rate (tdt_agent_set_epsilon; outside [0, 1] throws).
    void set_epsilon(double epsilon) { check(tdt_agent_set_epsilon(handle_.get(), epsilon)); }

    /// Turns learning on or off (tdt_agent_set_learning).
    void set_learning(bool learning) { check(tdt_agent_set_learning(handle_.get(), learning)); }

    /// Whether the agent learns (tdt_agent_learning).
    bool learning() const {
        bool on = false;
        check(tdt_agent_learning(handle_.get(), &on));
        return on;
    }

    /// A greedy action, without learning (tdt_agent_greedy_action).
    uint32_t greedy_action(const std::vector<uint32_t> &features,
                           const std::vector<double> &offsets = {}) {
        uint32_t action = 0;
        check(tdt_agent_greedy_action(handle_.get(), features.data(), features.size(),
                                      offsets_ptr(offsets), offsets.size(), &action));
        return action;
    }

    /// Records the tile coder once (tdt_agent_set_tile_coder), for save_described,
    /// save_file_described and the check of every later load.
    void set_tile_coder(const TileCoder &coder) {
        check(tdt_agent_set_tile_coder(handle_.get(), coder.layout, coder.num_tilings,
                                       coder.tile_widths.data(), coder.tile_widths.size()));
    }

    /// The snapshot with the recorded tile coder (tdt_agent_save_described).
    std::vector<uint8_t> save_described() const {
        size_t len = 0;
        tdt_status s = tdt_agent_save_described(handle_.get(), nullptr, 0, &len);
        if (s != TDT_STATUS_BUFFER_TOO_SMALL) {
            check(s);
        }
        std::vector<uint8_t> bytes(len);
        check(tdt_agent_save_described(handle_.get(), bytes.data(), bytes.size(), &len));
        bytes.resize(len);
        return bytes;
    }

    /// Writes the snapshot with the recorded tile coder to `path` atomically.
    void save_file_described(const std::string &path) const {
        check(tdt_agent_save_file_described(handle_.get(), path.c_str()));
    }

    /// The snapshot of the Q-function with tile coder `coder`.
    std::vector<uint8_t> save(const TileCoder &coder) const {
        size_t len = 0;
        check(tdt_agent_snapshot_len(handle_.get(), coder.layout, coder.num_tilings,
                                     coder.tile_widths.data(), coder.tile_widths.size(), &len));
        std::vector<uint8_t> bytes(len);
        size_t written = 0;
        check(tdt_agent_save(handle_.get(), coder.layout, coder.num_tilings,
                             coder.tile_widths.data(), coder.tile_widths.size(), bytes.data(),
                             bytes.size(), &written));
        bytes.resize(written);
        return bytes;
    }

    /// Writes the snapshot to `path` atomically.
    void save_file(const TileCoder &coder, const std::string &path) const {
        check(tdt_agent_save_file(handle_.get(), coder.layout, coder.num_tilings,
                                  coder.tile_widths.data(), coder.tile_widths.size(),
                                  path.c_str()));
    }

    /// Replaces the weights with a snapshot's; on error the agent is unchanged.
    void load(const std::vector<uint8_t> &bytes) {
        check(tdt_agent_load(handle_.get(), bytes.data(), bytes.size()));
    }

    /// tdt_agent_load_file.
    void load_file(const std::string &path) {
        check(tdt_agent_load_file(handle_.get(), path.c_str()));
    }

    /// The C handle, for calls the wrapper does not cover (still owned by this object).
    tdt_agent *get() const noexcept { return handle_.get(); }

  private:
    static const double *offsets_ptr(const std::vector<double> &o) {
        return o.empty() ? nullptr : o.data();
    }
    detail::Handle<tdt_agent, tdt_agent_free> handle_;
    uint32_t actions_;
};

/// A frozen source Q-function (tdt_source).
class Source {
  public:
    static Source from_bytes(const std::vector<uint8_t> &bytes) {
        tdt_source *p = nullptr;
        check(tdt_source_from_bytes(bytes.data(), bytes.size(), &p));
        return Source(p);
    }
    static Source from_file(const std::string &path) {
        tdt_source *p = nullptr;
        check(tdt_source_from_file(path.c_str(), &p));
        return Source(p);
    }
    /// Q_source(state, a) for every source action.
    std::vector<double> values(const std::vector<double> &state) const {
        uint32_t actions = 0, inputs = 0;
        check(tdt_source_shape(handle_.get(), &actions, &inputs));
        std::vector<double> out(actions);
        check(tdt_source_values(handle_.get(), state.data(), state.size(), out.data(),
                                out.size()));
        return out;
    }
    const tdt_source *get() const noexcept { return handle_.get(); }

  private:
    explicit Source(tdt_source *p) : handle_(p) {}
    detail::Handle<tdt_source, tdt_source_free> handle_;
};

/// One index mapping: source variable j <- target variable state_from[j]; target action b
/// -> source action action_to[b] or TDT_UNMAPPED.
struct IndexMapping {
    std::vector<uint32_t> state_from;
    std::vector<int32_t> action_to;
};

/// A transfer method over a pool of mappings (tdt_transfer).
class Transfer {
  public:
    Transfer(uint32_t method, const Source &source, size_t target_state_len,
             const std::vector<IndexMapping> &pool, uint64_t seed = 0,
             uint32_t reuse_mapping = 0)
        : actions_(pool.empty() ? 0 : pool.front().action_to.size()) {
        std::vector<tdt_index_mapping> maps;
        maps.reserve(pool.size());
        for (const IndexMapping &m : pool) {
            maps.push_back(tdt_index_mapping{m.state_from.data(), m.state_from.size(),
                                             m.action_to.data(), m.action_to.size()});
        }
        tdt_transfer *p = nullptr;
        check(tdt_transfer_new(method, reuse_mapping, source.get(), target_state_len,
                               maps.data(), maps.size(), seed, &p));
        handle_.reset(p);
    }

    /// The offsets for `state`; random mappings draw from `agent`'s generator if given.
    std::vector<double> offsets(const std::vector<double> &state, Agent *agent = nullptr) {
        std::vector<double> out(actions_);
        check(tdt_transfer_offsets(handle_.get(), agent != nullptr ? agent->get() : nullptr,
                                   state.data(), state.size(), out.data(), out.size(),
                                   nullptr));
        return out;
    }

    /// Value-Addition decides under the reading named by `start`, `recognition` and
    /// `ties` (tdt_transfer_set_reading); an unknown name throws tdt::Error
    /// (TDT_STATUS_INVALID_PARAMETER, listing the valid names), a recognition the source
    /// holds no data for TDT_STATUS_RECOGNITION_UNAVAILABLE.
    void set_reading(const std::string &start, const std::string &recognition,
                     const std::string &ties) {
        check(tdt_transfer_set_reading(handle_.get(), start.c_str(), recognition.c_str(),
                                       ties.c_str()));
    }

    uint64_t decisions() const {
        uint64_t d = 0;
        check(tdt_transfer_usage_decisions(handle_.get(), &d));
        return d;
    }

    /// Decisions at which no mapping was recognized (nothing added).
    uint64_t unrecognized() const {
        uint64_t d = 0;
        check(tdt_transfer_usage_unrecognized(handle_.get(), &d));
        return d;
    }

    /// Share of decisions, in [0, 1], that chose mapping `i`.
    double share(size_t i) const {
        double s = 0.0;
        check(tdt_transfer_usage_share(handle_.get(), i, &s));
        return s;
    }

  private:
    detail::Handle<tdt_transfer, tdt_transfer_free> handle_;
    size_t actions_;
};

/// Mountain Car 2D or 3D (tdt_mountain_car).
class MountainCar {
  public:
    struct Step {
        std::vector<double> state;
        double reward;
        bool terminated;
        bool truncated;
    };

    explicit MountainCar(uint32_t dimensions, uint32_t max_steps = TDT_MC_PAPER_MAX_STEPS) {
        tdt_mountain_car *p = nullptr;
        check(tdt_mountain_car_new(dimensions, max_steps, &p));
        handle_.reset(p);
        check(tdt_mountain_car_shape(p, &state_len_, &actions_));
    }

    uint32_t actions() const noexcept { return actions_; }

    std::vector<double> reset() {
        std::vector<double> s(state_len_);
        check(tdt_mountain_car_reset(handle_.get(), s.data(), s.size()));
        return s;
    }

    Step step(uint32_t action) {
        Step r{std::vector<double>(state_len_), 0.0, false, false};
        tdt_mc_transition t{};
        check(tdt_mountain_car_step(handle_.get(), action, r.state.data(), r.state.size(), &t));
        r.reward = t.reward;
        r.terminated = t.terminated;
        r.truncated = t.truncated;
        return r;
    }

    /// `state` in tile units.
    std::vector<double> tile_inputs(const std::vector<double> &state) const {
        std::vector<double> out(state_len_);
        check(tdt_mountain_car_tile_inputs(handle_.get(), state.data(), state.size(),
                                           out.data(), out.size()));
        return out;
    }

  private:
    detail::Handle<tdt_mountain_car, tdt_mountain_car_free> handle_;
    size_t state_len_ = 0;
    uint32_t actions_ = 0;
};

/// The keepaway learner's settings for `keepers` v `takers` (tdt_keepaway_sarsa_config).
inline tdt_sarsa_config keepaway_sarsa_config(uint32_t keepers, uint32_t takers) {
    tdt_sarsa_config c{};
    check(tdt_keepaway_sarsa_config(keepers, takers, &c));
    return c;
}

namespace detail {
/// The number of keepaway state variables, `4K + 2T - 3`, after the C ABI has checked the
/// counts (throws tdt::Error for counts it refuses), so that no buffer is ever sized from
/// counts out of range (`4K + 2T - 3` wraps for K = 0).
inline size_t keepaway_state_len(uint32_t keepers, uint32_t takers) {
    tdt_sarsa_config c{};
    check(tdt_keepaway_sarsa_config(keepers, takers, &c));
    return 4 * static_cast<size_t>(keepers) + 2 * static_cast<size_t>(takers) - 3;
}
} // namespace detail

/// The tile width of each keepaway state variable (tdt_keepaway_tile_widths). Counts out
/// of range throw tdt::Error (TDT_STATUS_INVALID_PARAMETER).
inline std::vector<double> keepaway_tile_widths(uint32_t keepers, uint32_t takers) {
    std::vector<double> w(detail::keepaway_state_len(keepers, takers));
    check(tdt_keepaway_tile_widths(keepers, takers, w.data(), w.size()));
    return w;
}

/// The tile widths the UT keepaway framework gives its learner
/// (tdt_keepaway_framework_tile_widths). Counts out of range throw tdt::Error.
inline std::vector<double> keepaway_framework_tile_widths(uint32_t keepers, uint32_t takers) {
    std::vector<double> w(detail::keepaway_state_len(keepers, takers));
    check(tdt_keepaway_framework_tile_widths(keepers, takers, w.data(), w.size()));
    return w;
}

/// The learner's features of a keepaway state with the caller's tile widths, one per state
/// variable (tdt_keepaway_features_with_widths).
inline std::vector<uint32_t> keepaway_features_with_widths(uint32_t keepers, uint32_t takers,
                                                           uint32_t hash_bits,
                                                           const std::vector<double> &widths,
                                                           const double *state,
                                                           size_t state_len) {
    std::vector<uint32_t> out(static_cast<size_t>(keepers) * TDT_KEEPAWAY_NUM_TILINGS *
                              detail::keepaway_state_len(keepers, takers));
    check(tdt_keepaway_features_with_widths(keepers, takers, hash_bits, widths.data(),
                                            widths.size(), state, state_len, out.data(),
                                            out.size()));
    return out;
}

/// The tile coder a keepaway snapshot records: 32 one-dimensional tilings per variable.
inline TileCoder keepaway_tile_coder(uint32_t keepers, uint32_t takers) {
    return TileCoder{TDT_LAYOUT_PER_VARIABLE, TDT_KEEPAWAY_NUM_TILINGS,
                     keepaway_tile_widths(keepers, takers)};
}

/// The learner's features of a keepaway state (tdt_keepaway_features). Counts out of
/// range throw tdt::Error (TDT_STATUS_INVALID_PARAMETER), a wrong `state_len`
/// tdt::Error (TDT_STATUS_LENGTH_MISMATCH).
inline std::vector<uint32_t> keepaway_features(uint32_t keepers, uint32_t takers,
                                               uint32_t hash_bits, const double *state,
                                               size_t state_len) {
    std::vector<uint32_t> out(static_cast<size_t>(keepers) * TDT_KEEPAWAY_NUM_TILINGS *
                              detail::keepaway_state_len(keepers, takers));
    check(tdt_keepaway_features(keepers, takers, hash_bits, state, state_len, out.data(),
                                out.size()));
    return out;
}

/// The TDT_KEEPAWAY_PERCEPTION_* value named `name`, "full" or "server"
/// (tdt_keepaway_perception_from_name); an unknown name throws tdt::Error
/// (TDT_STATUS_INVALID_PARAMETER) whose what() names it and lists the valid ones.
inline uint32_t keepaway_perception_from_name(const std::string &name) {
    uint32_t p = 0;
    check(tdt_keepaway_perception_from_name(name.c_str(), &p));
    return p;
}

/// The name of a TDT_KEEPAWAY_PERCEPTION_* value ("full" or "server"); a value that is
/// no perception throws tdt::Error (TDT_STATUS_INVALID_PARAMETER).
inline std::string keepaway_perception_name(uint32_t perception) {
    const char *name = tdt_keepaway_perception_name(perception);
    if (name == nullptr) {
        throw Error(TDT_STATUS_INVALID_PARAMETER, "not a TDT_KEEPAWAY_PERCEPTION_* value");
    }
    return std::string(name);
}

/// The keepaway simulator (tdt_keepaway).
class Keepaway {
  public:
    Keepaway(uint32_t keepers, uint32_t takers, double region_m = 25.0,
             uint32_t policy = TDT_KEEPAWAY_POLICY_LEARNING, uint64_t seed = 0)
        : keepers_(keepers), takers_(takers) {
        tdt_keepaway *p = nullptr;
        check(tdt_keepaway_new(keepers, takers, region_m, policy, seed, &p));
        handle_.reset(p);
        uint32_t actions = 0;
        check(tdt_keepaway_shape(p, &state_len_, &actions, &positions_len_, &frame_len_));
    }

    uint32_t keepers() const noexcept { return keepers_; }
    uint32_t takers() const noexcept { return takers_; }
    size_t state_len() const noexcept { return state_len_; }
    size_t positions_len() const noexcept { return positions_len_; }

    void reset() { check(tdt_keepaway_reset(handle_.get())); }

    /// How the players perceive the field, TDT_KEEPAWAY_PERCEPTION_FULL (the default) or
    /// _SERVER (tdt_keepaway_set_perception): only between episodes, else tdt::Error with
    /// TDT_STATUS_EPISODE_STATE; a new perception is a fresh simulator on the same
    /// generator.
    void set_perception(uint32_t perception) {
        check(tdt_keepaway_set_perception(handle_.get(), perception));
    }

    /// The players' perception (TDT_KEEPAWAY_PERCEPTION_*).
    uint32_t perception() const {
        uint32_t p = 0;
        check(tdt_keepaway_perception(handle_.get(), &p));
        return p;
    }

    /// One step: a decision to make, a cycle, or the episode's end.
    tdt_keepaway_event step() {
        tdt_keepaway_event e{};
        check(tdt_keepaway_step(handle_.get(), &e));
        return e;
    }

    void decide(uint32_t keeper, uint32_t action) {
        check(tdt_keepaway_decide(handle_.get(), keeper, action));
    }

    /// The state variables seen by `keeper` as the ball holder.
    std::vector<double> state_vars(uint32_t keeper) const {
        std::vector<double> s(state_len_);
        check(tdt_keepaway_state_vars(handle_.get(), keeper, s.data(), s.size()));
        return s;
    }

    /// The positions seen by `keeper` (holder, teammates, takers, sorted by distance).
    std::vector<double> positions(uint32_t keeper) const {
        std::vector<double> p(positions_len_);
        check(tdt_keepaway_positions(handle_.get(), keeper, p.data(), p.size()));
        return p;
    }

    /// Ball (x, y, vx, vy), then (x, y, angle) of every keeper and taker.
    std::vector<double> frame() const {
        std::vector<double> f(frame_len_);
        check(tdt_keepaway_frame(handle_.get(), f.data(), f.size()));
        return f;
    }

    /// Seconds since the episode started.
    double seconds() const {
        uint32_t cycle = 0;
        double s = 0.0;
        check(tdt_keepaway_time(handle_.get(), &cycle, &s));
        return s;
    }

    /// Cycles since `keeper`'s last decision, or -1 if it has not decided this episode.
    long cycles_since_decision(uint32_t keeper) const {
        bool decided = false;
        uint32_t cycles = 0;
        check(tdt_keepaway_cycles_since_decision(handle_.get(), keeper, &decided, &cycles));
        return decided ? static_cast<long>(cycles) : -1;
    }

    tdt_keepaway *get() const noexcept { return handle_.get(); }

  private:
    detail::Handle<tdt_keepaway, tdt_keepaway_free> handle_;
    uint32_t keepers_;
    uint32_t takers_;
    size_t state_len_ = 0;
    size_t positions_len_ = 0;
    size_t frame_len_ = 0;
};

/// A transfer method over all keepaway subset mappings from a `Kt v Tt` target to a
/// `Ks v Ts` source (tdt_keepaway_transfer); it reads the target keeper's positions.
class KeepawayTransfer {
  public:
    KeepawayTransfer(const Source &source, uint32_t target_keepers, uint32_t target_takers,
                     uint32_t source_keepers, uint32_t source_takers,
                     uint32_t method = TDT_METHOD_VALUE_ADDITION_MEAN, uint64_t seed = 0)
        : actions_(target_keepers), source_keepers_(source_keepers),
          source_takers_(source_takers) {
        tdt_keepaway_transfer *p = nullptr;
        check(tdt_keepaway_transfer_new(source.get(), target_keepers, target_takers,
                                        source_keepers, source_takers, method, seed, &p));
        handle_.reset(p);
    }

    /// The offsets for a keeper's positions; `chosen` (if given) gets the mapping or -1.
    std::vector<double> offsets(const double *positions, size_t len, int32_t *chosen = nullptr) {
        std::vector<double> out(actions_);
        check(tdt_keepaway_transfer_offsets(handle_.get(), positions, len, out.data(),
                                            out.size(), chosen));
        return out;
    }

    /// Value-Addition decides under the named reading (tdt_keepaway_transfer_set_reading;
    /// the errors of Transfer::set_reading).
    void set_reading(const std::string &start, const std::string &recognition,
                     const std::string &ties) {
        check(tdt_keepaway_transfer_set_reading(handle_.get(), start.c_str(),
                                                recognition.c_str(), ties.c_str()));
    }

    size_t num_mappings() const {
        size_t n = 0;
        check(tdt_keepaway_transfer_num_mappings(handle_.get(), &n));
        return n;
    }

    uint64_t decisions() const {
        uint64_t d = 0;
        check(tdt_keepaway_transfer_usage_decisions(handle_.get(), &d));
        return d;
    }

    uint64_t chosen(size_t mapping) const {
        uint64_t c = 0;
        check(tdt_keepaway_transfer_usage_chosen(handle_.get(), mapping, &c));
        return c;
    }

    /// The kept teammates' ranks (1 = closest) and takers' ranks (0 = closest).
    std::pair<std::vector<uint32_t>, std::vector<uint32_t>> mapping(size_t i) const {
        std::vector<uint32_t> mates(source_keepers_ - 1), takers(source_takers_);
        check(tdt_keepaway_transfer_mapping(handle_.get(), i, mates.data(), mates.size(),
                                            takers.data(), takers.size()));
        return {mates, takers};
    }

  private:
    detail::Handle<tdt_keepaway_transfer, tdt_keepaway_transfer_free> handle_;
    size_t actions_;
    uint32_t source_keepers_;
    uint32_t source_takers_;
};

} // namespace tdt

#endif // TD_TRANSFER_HPP
