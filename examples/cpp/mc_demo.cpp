// Mountain Car 2D -> 3D with Value-Addition through the C++ wrapper td_transfer.hpp.
//
// Usage: mc_demo [source_episodes=50] [target_episodes=30] [seed=1]
//
// Trains an MC2D source recording the tiles it visits, snapshots it into memory (format
// version 2, with the visit map), loads it as a frozen source, learns MC3D with
// Value-Addition (mean) over the paper's seven mappings under the `visited` recognition
// and prints the learning curve; it also shows that a damaged snapshot and an unknown
// reading name are reported as a tdt::Error.
#include "td_transfer.hpp"

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <utility>
#include <vector>

namespace {

constexpr uint32_t kTilings = 14;
constexpr uint32_t kTableBits = 20;

std::vector<uint32_t> features(const tdt::MountainCar &env, const std::vector<double> &state) {
    return tdt::action_tiles_hashed(kTableBits, kTilings, env.tile_inputs(state), env.actions());
}

// One episode, offsets before features at every decision (the Rust experiments' order).
uint32_t run_episode(tdt::MountainCar &env, tdt::Agent &agent, tdt::Transfer *transfer) {
    auto observe = [&](const std::vector<double> &s, std::vector<double> &offsets) {
        if (transfer != nullptr) {
            offsets = transfer->offsets(s, &agent);
        }
        return features(env, s);
    };
    std::vector<double> offsets;
    std::vector<double> state = env.reset();
    uint32_t action = agent.start_episode(observe(state, offsets), offsets);
    for (uint32_t steps = 1;; ++steps) {
        tdt::MountainCar::Step t = env.step(action);
        if (t.terminated) {
            agent.end_episode(t.reward);
            return steps;
        }
        std::vector<uint32_t> f = observe(t.state, offsets);
        if (t.truncated) {
            agent.truncate_episode(t.reward, f, offsets);
            return steps;
        }
        action = agent.step(t.reward, f, offsets);
    }
}

unsigned long arg(int argc, char **argv, int i, unsigned long fallback) {
    return argc > i ? std::strtoul(argv[i], nullptr, 10) : fallback;
}

} // namespace

int main(int argc, char **argv) {
    try {
        const unsigned long source_episodes = arg(argc, argv, 1, 50);
        const unsigned long target_episodes = arg(argc, argv, 2, 30);
        const uint64_t seed = arg(argc, argv, 3, 1);

        tdt_sarsa_config config = tdt::Agent::defaults(3, kTilings);
        config.table_bits = kTableBits;
        config.seed = seed;
        tdt::Agent source_agent(config);
        source_agent.record_visits(true);
        tdt::MountainCar mc2d(2);
        std::printf("source curve:");
        for (unsigned long e = 0; e < source_episodes; ++e) {
            std::printf(" %u", run_episode(mc2d, source_agent, nullptr));
        }
        std::printf("\n");

        const tdt::TileCoder coder{TDT_LAYOUT_JOINT, kTilings,
                                   {TDT_MC_POSITION_TILE_WIDTH, TDT_MC_VELOCITY_TILE_WIDTH}};
        std::vector<uint8_t> snapshot = source_agent.save(coder);
        std::vector<uint8_t> damaged = snapshot;
        damaged[damaged.size() / 2] ^= 0x01;
        try {
            tdt::Source::from_bytes(damaged);
            std::fprintf(stderr, "a damaged snapshot was accepted\n");
            return 1;
        } catch (const tdt::Error &e) {
            std::printf("damaged snapshot rejected: status %d: %s\n", static_cast<int>(e.status()),
                        e.what());
        }
        tdt::Source source = tdt::Source::from_bytes(snapshot);

        const int32_t U = TDT_UNMAPPED;
        const std::vector<tdt::IndexMapping> pool = {
            {{0, 2}, {1, 0, 2, U, U}}, {{1, 3}, {1, U, U, 0, 2}}, {{0, 3}, {1, 0, 2, U, U}},
            {{1, 2}, {1, U, U, 0, 2}}, {{2, 0}, {1, 0, 2, U, U}}, {{0, 2}, {0, 2, 1, U, U}},
            {{3, 0}, {2, 1, U, U, 0}},
        };
        tdt::Transfer transfer(TDT_METHOD_VALUE_ADDITION_MEAN, source, 4, pool, seed);
        try {
            transfer.set_reading("negative-infinity", "seen", "first");
            std::fprintf(stderr, "an unknown recognition was accepted\n");
            return 1;
        } catch (const tdt::Error &e) {
            std::printf("unknown recognition rejected: %s\n", e.what());
        }
        transfer.set_reading("negative-infinity", "visited", "first");

        config = tdt::Agent::defaults(5, kTilings);
        config.alpha = 0.2;
        config.table_bits = kTableBits;
        config.seed = seed + 1;
        tdt::Agent target(config);
        tdt::MountainCar mc3d(3);
        std::printf("target curve:");
        for (unsigned long e = 0; e < target_episodes; ++e) {
            std::printf(" %u", run_episode(mc3d, target, &transfer));
        }
        std::printf("\nmapping shares over %llu decisions (%llu with none recognized):",
                    static_cast<unsigned long long>(transfer.decisions()),
                    static_cast<unsigned long long>(transfer.unrecognized()));
        for (size_t i = 0; i < pool.size(); ++i) {
            std::printf(" %.3f", transfer.share(i));
        }
        std::printf("\n");

        tdt::Agent moved = std::move(target);
        try {
            target.epsilon();
            std::fprintf(stderr, "a moved-from agent answered\n");
            return 1;
        } catch (const tdt::Error &e) {
            std::printf("moved-from agent: %s\n", tdt::status_message(e.status()).c_str());
        }
        std::printf("final epsilon %.6f\n", moved.epsilon());
        return 0;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
}
