// Keepaway 3v2 -> 4v3 with Value-Addition, through an SMDPAgent-like class.
//
// Usage: keepaway_smdp [source_episodes=600] [target_episodes=300] [seed=1] [dir=.]
//                      [baseline=0] [perception=full]
//
// TdtSmdpAgent has methods named as the UT keepaway framework's SMDPAgent's
// (startEpisode, step, endEpisode), backed by td-transfer: a Sarsa agent with the
// framework's LinearSarsaAgent settings, the keepaway tile features (32 one-dimensional
// tilings per variable, 3 m / 10 degrees) and, optionally, Value-Addition over all the
// subset mappings from a smaller source task. It is not an SMDPAgent: it has no base
// class, no setParams, another constructor, rewards in seconds (the framework gives
// cycles) and an endEpisode that the host must call only on keepers that acted. The
// drop-in for the framework, which derives from SMDPAgent and is loaded with ext=, is
// examples/keepaway-framework. Here our simulator plays the player's part:
//   1. train 3v2 keepers for source_episodes episodes and save each keeper's snapshot;
//   2. load the snapshots as frozen sources and train 4v3 keepers with Value-Addition
//      (mean) over the C(3,2) * C(3,2) = 9 mappings, keeper i using source i mod 3;
//   3. print the moving average of episode duration (s) against simulated hours, and
//      the mapping usage;
//   4. with baseline=1, also train 4v3 keepers without transfer (same seeds) to compare.
// Every simulator perceives the field by `perception`: "full" (the exact state) or
// "server" (the soccer server's sees every 150 ms and the framework's world models,
// tdt_keepaway_set_perception); an unknown name exits with status 2 and the valid names.
#include "td_transfer.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace {

/// A keepaway learner with methods named as SMDPAgent's (not one: see the top comment).
class TdtSmdpAgent {
  public:
    /// `numFeatures` state variables (4K + 2T - 3) and `numActions` actions (K) of a
    /// K v T task; `seed` seeds the learner's exploration; `transfer`, if given, adds
    /// Value-Addition offsets computed from the positions given to setPositions.
    TdtSmdpAgent(int numFeatures, int numActions, int numTakers, uint64_t seed,
                 std::unique_ptr<tdt::KeepawayTransfer> transfer = nullptr)
        : numFeatures_(numFeatures), keepers_(static_cast<uint32_t>(numActions)),
          takers_(static_cast<uint32_t>(numTakers)), config_(config(keepers_, takers_, seed)),
          agent_(config_), transfer_(std::move(transfer)) {
        if (numFeatures != static_cast<int>(4 * keepers_ + 2 * takers_ - 3)) {
            throw tdt::Error(TDT_STATUS_LENGTH_MISMATCH, "numFeatures is not 4K + 2T - 3");
        }
    }

    /// The positions the keeper sees as the ball holder (holder, teammates and takers
    /// sorted by distance, 2 (K + T) values): the observation of the mappings. Call before
    /// startEpisode / step when transferring.
    void setPositions(const double positions[]) {
        positions_.assign(positions, positions + 2 * (keepers_ + takers_));
    }

    int startEpisode(double state[]) {
        std::vector<double> offsets = transferOffsets();
        return static_cast<int>(agent_.start_episode(features(state), offsets));
    }

    /// `reward` is the time since the last decision in seconds (the framework's
    /// keeperReward is in cycles, 10 a second); the SMDP duration is that time in 100 ms
    /// cycles.
    int step(double reward, double state[]) {
        std::vector<double> offsets = transferOffsets();
        return static_cast<int>(agent_.step(reward, features(state), offsets, cycles(reward)));
    }

    /// Only for a keeper that acted in the episode (throws tdt::Error otherwise).
    void endEpisode(double reward) { agent_.end_episode(reward); }

    /// The snapshot of the learned Q-function, for use as a transfer source.
    void saveSource(const std::string &path) const {
        agent_.save_file(tdt::keepaway_tile_coder(keepers_, takers_), path);
    }

    const tdt::KeepawayTransfer *transfer() const noexcept { return transfer_.get(); }

  private:
    static tdt_sarsa_config config(uint32_t k, uint32_t t, uint64_t seed) {
        tdt_sarsa_config c = tdt::keepaway_sarsa_config(k, t);
        c.seed = seed;
        return c;
    }
    static uint32_t cycles(double seconds) {
        long c = std::lround(seconds * 10.0);
        return c < 1 ? 1u : static_cast<uint32_t>(c);
    }
    std::vector<uint32_t> features(const double state[]) const {
        return tdt::keepaway_features(keepers_, takers_, config_.table_bits, state,
                                      static_cast<size_t>(numFeatures_));
    }
    std::vector<double> transferOffsets() {
        if (!transfer_) {
            return {};
        }
        if (positions_.empty()) {
            throw tdt::Error(TDT_STATUS_EPISODE_STATE, "setPositions before deciding");
        }
        return transfer_->offsets(positions_.data(), positions_.size());
    }

    int numFeatures_;
    uint32_t keepers_;
    uint32_t takers_;
    tdt_sarsa_config config_;
    tdt::Agent agent_;
    std::unique_ptr<tdt::KeepawayTransfer> transfer_;
    std::vector<double> positions_;
};

/// Runs one episode of `sim` with keeper i played by agents[i]; returns its seconds.
double run_episode(tdt::Keepaway &sim, std::vector<TdtSmdpAgent> &agents) {
    sim.reset();
    for (;;) {
        tdt_keepaway_event e = sim.step();
        if (e.kind == TDT_KEEPAWAY_DECISION) {
            TdtSmdpAgent &agent = agents[e.keeper];
            std::vector<double> state = sim.state_vars(e.keeper);
            if (agent.transfer() != nullptr) {
                agent.setPositions(sim.positions(e.keeper).data());
            }
            int action = e.has_previous ? agent.step(0.1 * e.since_last, state.data())
                                        : agent.startEpisode(state.data());
            sim.decide(e.keeper, static_cast<uint32_t>(action));
        } else if (e.kind == TDT_KEEPAWAY_ENDED) {
            // The framework ends every episode with endEpisode (the one-hour time limit,
            // a truncation, is not reached by these runs).
            for (uint32_t i = 0; i < sim.keepers(); ++i) {
                long c = sim.cycles_since_decision(i);
                if (c >= 0) {
                    agents[i].endEpisode(0.1 * static_cast<double>(c));
                }
            }
            return sim.seconds();
        }
    }
}

/// Trains `episodes` episodes and prints the moving average (window 20) against hours.
void learn(const char *name, tdt::Keepaway &sim, std::vector<TdtSmdpAgent> &agents,
           unsigned long episodes) {
    const size_t window = 20;
    const unsigned long every = episodes >= 10 ? episodes / 10 : 1;
    std::deque<double> recent;
    double sum = 0.0, hours = 0.0;
    std::printf("%s: episode  sim_hours  moving_avg_s(last %zu)\n", name, window);
    for (unsigned long ep = 1; ep <= episodes; ++ep) {
        double s = run_episode(sim, agents);
        hours += s / 3600.0;
        recent.push_back(s);
        sum += s;
        if (recent.size() > window) {
            sum -= recent.front();
            recent.pop_front();
        }
        if (ep % every == 0 || ep == episodes) {
            std::printf("%s: %7lu  %9.4f  %8.2f\n", name, ep, hours,
                        sum / static_cast<double>(recent.size()));
        }
    }
}

unsigned long arg(int argc, char **argv, int i, unsigned long fallback) {
    return argc > i ? std::strtoul(argv[i], nullptr, 10) : fallback;
}

} // namespace

int main(int argc, char **argv) {
    try {
        const unsigned long source_episodes = arg(argc, argv, 1, 600);
        const unsigned long target_episodes = arg(argc, argv, 2, 300);
        const uint64_t seed = arg(argc, argv, 3, 1);
        const std::string dir = argc > 4 ? argv[4] : ".";
        const bool baseline = arg(argc, argv, 5, 0) != 0;
        uint32_t perception = TDT_KEEPAWAY_PERCEPTION_FULL;
        try {
            perception = tdt::keepaway_perception_from_name(argc > 6 ? argv[6] : "full");
        } catch (const tdt::Error &e) {
            if (e.status() != TDT_STATUS_INVALID_PARAMETER) {
                throw;
            }
            std::fprintf(stderr, "keepaway_smdp: %s\n", e.what());
            return 2;
        }
        std::printf("perception: %s\n", tdt::keepaway_perception_name(perception).c_str());

        // 1. 3v2 source keepers.
        tdt::Keepaway sim3(3, 2, 25.0, TDT_KEEPAWAY_POLICY_LEARNING, seed);
        sim3.set_perception(perception);
        std::vector<TdtSmdpAgent> keepers3;
        for (uint32_t i = 0; i < 3; ++i) {
            keepers3.emplace_back(13, 3, 2, seed * 100 + i);
        }
        learn("3v2", sim3, keepers3, source_episodes);
        std::vector<std::string> paths;
        for (uint32_t i = 0; i < 3; ++i) {
            paths.push_back(dir + "/keepaway-3v2-keeper" + std::to_string(i) + ".tdtq");
            keepers3[i].saveSource(paths.back());
        }
        keepers3.clear();

        // A damaged snapshot is reported, not crashed on.
        try {
            tdt::Source::from_bytes(std::vector<uint8_t>(16, 0xAB));
            std::fprintf(stderr, "a damaged snapshot was accepted\n");
            return 1;
        } catch (const tdt::Error &e) {
            std::printf("damaged snapshot rejected: status %d (%s)\n",
                        static_cast<int>(e.status()), e.what());
        }

        // Counts out of range are a tdt::Error, never a buffer sized from a wrapped
        // 4K + 2T - 3 (std::bad_alloc for K = 0); issue 17, D8.
        const uint32_t bad_counts[][2] = {{0, 1}, {0, 0}, {1, 0}, {7, 1}, {3, 6},
                                          {0xFFFFFFFFu, 0xFFFFFFFFu}};
        for (const auto &kt : bad_counts) {
            const double state[1] = {0.0};
            for (int which = 0; which < 2; ++which) {
                try {
                    if (which == 0) {
                        tdt::keepaway_tile_widths(kt[0], kt[1]);
                    } else {
                        tdt::keepaway_features(kt[0], kt[1], 18, state, 1);
                    }
                    std::fprintf(stderr, "%uv%u keepaway counts were accepted\n", kt[0], kt[1]);
                    return 1;
                } catch (const tdt::Error &e) {
                    if (e.status() != TDT_STATUS_INVALID_PARAMETER) {
                        std::fprintf(stderr, "%uv%u: status %d, not INVALID_PARAMETER\n", kt[0],
                                     kt[1], static_cast<int>(e.status()));
                        return 1;
                    }
                }
            }
        }
        // A wrong state length is a tdt::Error too.
        try {
            const double state[1] = {0.0};
            tdt::keepaway_features(3, 2, 18, state, 1);
            std::fprintf(stderr, "a 1-variable 3v2 state was accepted\n");
            return 1;
        } catch (const tdt::Error &e) {
            if (e.status() != TDT_STATUS_LENGTH_MISMATCH) {
                std::fprintf(stderr, "wrong state length: status %d\n",
                             static_cast<int>(e.status()));
                return 1;
            }
        }
        std::printf("bad keepaway counts rejected with tdt::Error\n");

        // 2. 4v3 keepers with Value-Addition from the loaded sources.
        std::vector<tdt::Source> sources;
        for (const std::string &p : paths) {
            sources.push_back(tdt::Source::from_file(p));
        }
        tdt::Keepaway sim4(4, 3, 25.0, TDT_KEEPAWAY_POLICY_LEARNING, seed + 1);
        sim4.set_perception(perception);
        std::vector<TdtSmdpAgent> keepers4;
        for (uint32_t i = 0; i < 4; ++i) {
            keepers4.emplace_back(19, 4, 3, seed * 100 + 10 + i,
                                  std::make_unique<tdt::KeepawayTransfer>(
                                      sources[i % 3], 4, 3, 3, 2,
                                      TDT_METHOD_VALUE_ADDITION_MEAN, seed));
        }
        sources.clear(); // each transfer holds its own copy
        learn("4v3+VA", sim4, keepers4, target_episodes);
        std::vector<double> frame = sim4.frame();
        std::printf("last frame: ball at (%.2f, %.2f), %zu values\n", frame[0], frame[1],
                    frame.size());

        // 3. Mapping usage over the four keepers.
        const tdt::KeepawayTransfer &t0 = *keepers4[0].transfer();
        uint64_t total = 0;
        std::vector<uint64_t> chosen(t0.num_mappings(), 0);
        for (const TdtSmdpAgent &k : keepers4) {
            total += k.transfer()->decisions();
            for (size_t m = 0; m < chosen.size(); ++m) {
                chosen[m] += k.transfer()->chosen(m);
            }
        }
        std::printf("mapping usage over %llu decisions (teammate ranks | taker ranks):\n",
                    static_cast<unsigned long long>(total));
        for (size_t m = 0; m < chosen.size(); ++m) {
            std::pair<std::vector<uint32_t>, std::vector<uint32_t>> r = t0.mapping(m);
            std::printf("  mapping %zu  K%u K%u | T%u T%u  %6.2f%%%s\n", m, r.first[0] + 1,
                        r.first[1] + 1, r.second[0] + 1, r.second[1] + 1,
                        total > 0 ? 100.0 * static_cast<double>(chosen[m]) /
                                        static_cast<double>(total)
                                  : 0.0,
                        m == 0 ? "  (nearest agents)" : "");
        }

        // 4. The same 4v3 learners without transfer.
        if (baseline) {
            tdt::Keepaway sim(4, 3, 25.0, TDT_KEEPAWAY_POLICY_LEARNING, seed + 1);
            sim.set_perception(perception);
            std::vector<TdtSmdpAgent> keepers;
            for (uint32_t i = 0; i < 4; ++i) {
                keepers.emplace_back(19, 4, 3, seed * 100 + 10 + i);
            }
            learn("4v3", sim, keepers, target_episodes);
        }
        return 0;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "keepaway_smdp: %s\n", e.what());
        return 1;
    }
}
