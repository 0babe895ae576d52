// Plays the UT keepaway framework's calls to an `ext=` agent library through the project's
// keepaway simulator, as main.cc and KeepawayPlayer.cc make them:
// - main.cc: dlopen(library, RTLD_NOW), dlsym("createAgent"), one agent per keeper with
//   (WorldModel&, numFeatures, numActions, learning, resolutions, loadWeightsFile,
//   saveWeightsFile, hiveMind); the resolutions are the framework's widths;
// - KeepawayPlayer::keeperWithBall: startEpisode(state) at a keeper's first decision of an
//   episode, step(reward in cycles, state) at its later ones;
// - KeepawayPlayer::keeper: endEpisode(keeperReward()) on every keeper at every episode
//   end, also those that never held the ball; shutDown() at the end;
// - setParams once after creation (the framework's interface has it; its callers vary).
//
// Runs, each keeper its own agent: 3v2 learning (weights saved at shutdown); the saved
// 3v2 keepers loaded at construction and run greedily; 4v3 with Value-Addition from the
// saved 3v2 keeper 0 (TDT_VA_SOURCE); 4v3 without transfer. Prints each run's learning
// curve (mean episode duration per block) and fails unless 3v2 learned (its last block,
// and the loaded keepers' greedy block, longer than its first block), createAgent
// returned NULL for hiveMind and for a bad task, and every call succeeded.
//
// usage: framework_sim AGENT_LIBRARY DIR EPISODES_3V2 EPISODES_4V3 BLOCK
#include "SMDPAgent.h"
#include "WorldModel.h"

#include <td_transfer.hpp>

#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using CreateAgent = SMDPAgent *(*)(WorldModel &, int, int, bool, double *, char *, char *,
                                   bool);

/// dlopen'ed once, as main.cc does; closed at exit.
struct Library {
    explicit Library(const char *path) : handle(dlopen(path, RTLD_NOW)) {
        if (handle == nullptr) {
            throw std::runtime_error(std::string("dlopen: ") + dlerror());
        }
        create = reinterpret_cast<CreateAgent>(dlsym(handle, "createAgent"));
        if (create == nullptr) {
            throw std::runtime_error(std::string("dlsym createAgent: ") + dlerror());
        }
    }
    ~Library() { dlclose(handle); }
    Library(const Library &) = delete;
    Library &operator=(const Library &) = delete;
    void *handle;
    CreateAgent create = nullptr;
};

struct Run {
    std::string name;
    uint32_t keepers, takers;
    bool learning;
    std::string load; // per keeper: load + index + ".tdt"; empty: none
    std::string save;
    std::string source; // TDT_VA_SOURCE; empty: no transfer
    int episodes;
    uint64_t seed;
};

/// endEpisode calls on keepers that never acted in the episode, over all runs.
long idle_ends = 0;

/// One run of `r.episodes` episodes; returns the mean duration (s) of every block.
std::vector<double> play(const Library &lib, const Run &r, int block) {
    tdt::Keepaway sim(r.keepers, r.takers, 25.0, TDT_KEEPAWAY_POLICY_LEARNING, r.seed);
    std::vector<double> widths = tdt::keepaway_framework_tile_widths(r.keepers, r.takers);
    const int features = static_cast<int>(widths.size());
    if (r.source.empty()) {
        unsetenv("TDT_VA_SOURCE");
    } else {
        setenv("TDT_VA_SOURCE", r.source.c_str(), 1);
    }
    std::vector<std::unique_ptr<WorldModel>> worlds;
    std::vector<std::unique_ptr<SMDPAgent>> agents;
    for (uint32_t k = 0; k < r.keepers; k++) {
        worlds.push_back(std::make_unique<WorldModel>(sim.get(), k));
        setenv("TDT_SEED", std::to_string(r.seed * 100 + k).c_str(), 1);
        std::string load = r.load.empty() ? "" : r.load + std::to_string(k) + ".tdt";
        std::string save = r.save.empty() ? "" : r.save + std::to_string(k) + ".tdt";
        SMDPAgent *a = lib.create(*worlds.back(), features, static_cast<int>(r.keepers),
                                  r.learning, widths.data(), &load[0], &save[0], false);
        if (a == nullptr) {
            throw std::runtime_error(r.name + ": createAgent returned NULL");
        }
        agents.emplace_back(a);
        a->setParams(-1, -1);
    }
    std::vector<double> curve;
    double sum = 0.0;
    std::vector<double> state;
    for (int e = 1; e <= r.episodes; e++) {
        sim.reset();
        for (;;) {
            const tdt_keepaway_event ev = sim.step();
            if (ev.kind == TDT_KEEPAWAY_DECISION) {
                state = sim.state_vars(ev.keeper);
                SMDPAgent &a = *agents[ev.keeper];
                const int action = ev.has_previous
                                       ? a.step(static_cast<double>(ev.since_last), state.data())
                                       : a.startEpisode(state.data());
                if (action < 0 || static_cast<uint32_t>(action) >= r.keepers) {
                    throw std::runtime_error("action out of range");
                }
                sim.decide(ev.keeper, static_cast<uint32_t>(action));
            } else if (ev.kind == TDT_KEEPAWAY_ENDED) {
                for (uint32_t k = 0; k < r.keepers; k++) {
                    // keeperReward(): the cycles since the keeper's last action; a keeper
                    // that never acted gets 0 and must ignore it.
                    const long c = sim.cycles_since_decision(k);
                    idle_ends += c < 0 ? 1 : 0;
                    agents[k]->endEpisode(c < 0 ? 0.0 : static_cast<double>(c));
                }
                break;
            }
        }
        sum += sim.seconds();
        if (e % block == 0) {
            curve.push_back(sum / block);
            sum = 0.0;
        }
    }
    for (auto &a : agents) {
        a->shutDown();
    }
    std::printf("%s (%d episodes, mean episode duration in s per %d episodes):\n",
                r.name.c_str(), r.episodes, block);
    for (size_t i = 0; i < curve.size(); i++) {
        std::printf("  episodes %5zu-%5zu  %6.2f s\n", i * block + 1, (i + 1) * block,
                    curve[i]);
    }
    std::fflush(stdout);
    return curve;
}

} // namespace

int main(int argc, char **argv) {
    if (argc != 6) {
        std::fprintf(stderr,
                     "usage: %s AGENT_LIBRARY DIR EPISODES_3V2 EPISODES_4V3 BLOCK\n",
                     argv[0]);
        return 2;
    }
    try {
        const Library lib(argv[1]);
        const std::string dir = argv[2];
        const int n3 = std::atoi(argv[3]), n4 = std::atoi(argv[4]), block = std::atoi(argv[5]);
        if (n3 < 2 * block || n4 < block || block < 1) {
            throw std::invalid_argument("need EPISODES_3V2 >= 2 BLOCK and EPISODES_4V3 >= BLOCK");
        }
        // createAgent refuses what it cannot honour with NULL (main.cc: "No agent!").
        {
            tdt::Keepaway sim(3, 2);
            WorldModel wm(sim.get(), 0);
            std::vector<double> w = tdt::keepaway_framework_tile_widths(3, 2);
            char none[] = "";
            if (lib.create(wm, 13, 3, true, w.data(), none, none, true) != nullptr ||
                lib.create(wm, 12, 3, true, w.data(), none, none, false) != nullptr) {
                throw std::runtime_error("createAgent accepted hiveMind or a bad task");
            }
        }
        const std::string k3 = dir + "/k3v2_";
        const std::vector<double> learned =
            play(lib, Run{"3v2 learning", 3, 2, true, "", k3, "", n3, 1}, block);
        const std::vector<double> greedy =
            play(lib, Run{"3v2 loaded at construction, greedy", 3, 2, false, k3, "", "",
                          block, 2},
                 block);
        play(lib, Run{"4v3 Value-Addition from 3v2 keeper 0", 4, 3, true, "", dir + "/k4v3_va_",
                      k3 + "0.tdt", n4, 3},
             block);
        play(lib, Run{"4v3 no transfer", 4, 3, true, "", "", "", n4, 3}, block);
        if (!(learned.back() > learned.front() && greedy.front() > learned.front())) {
            std::fprintf(stderr,
                         "3v2 did not learn: %.2f s -> %.2f s, loaded greedy keepers %.2f s\n",
                         learned.front(), learned.back(), greedy.front());
            return 1;
        }
        std::printf("3v2 learned: %.2f s -> %.2f s; loaded greedy keepers: %.2f s; "
                    "endEpisode on keepers that never acted: %ld\n",
                    learned.front(), learned.back(), greedy.front(), idle_ends);
    } catch (const std::exception &e) {
        std::fprintf(stderr, "framework_sim: %s\n", e.what());
        return 1;
    }
    return 0;
}
