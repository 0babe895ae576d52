// td-transfer keepers for the UT keepaway framework (see tdt_keepaway_agent.h).
#include "tdt_keepaway_agent.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>

namespace tdt_framework {

namespace {

/// The keepers' learner settings with the generator seed `seed`.
tdt_sarsa_config keeperConfig(const Task &task, uint64_t seed) {
    tdt_sarsa_config c = tdt::keepaway_sarsa_config(task.keepers, task.takers);
    c.seed = seed;
    return c;
}

/// A C string argument of the framework: NULL and "" both mean "no file".
std::string fileArg(const char *s) { return s == nullptr ? std::string() : std::string(s); }

/// The source's task from its shape: K actions and 4K + 2T - 3 state variables.
Task sourceTask(const tdt::Source &source) {
    uint32_t actions = 0, inputs = 0;
    tdt::check(tdt_source_shape(source.get(), &actions, &inputs));
    return Task(static_cast<int>(inputs), static_cast<int>(actions));
}

} // namespace

Task::Task(int numFeatures, int numActions) : keepers(0), takers(0) {
    const int twice_takers = numFeatures - 4 * numActions + 3;
    if (numActions < 2 || numActions > 6 || twice_takers < 2 || twice_takers % 2 != 0 ||
        twice_takers / 2 > 5) {
        throw std::invalid_argument("numFeatures " + std::to_string(numFeatures) +
                                    " and numActions " + std::to_string(numActions) +
                                    " are not a keepaway task 2v1 ... 6v5 (4K + 2T - 3 "
                                    "features, K actions)");
    }
    keepers = static_cast<uint32_t>(numActions);
    takers = static_cast<uint32_t>(twice_takers / 2);
}

SarsaKeeper::SarsaKeeper(int numFeatures, int numActions, bool bLearn, double widths[],
                         char *loadWeightsFile, char *saveWeightsFile, bool hiveMind,
                         uint64_t seed)
    : SMDPAgent(numFeatures, numActions), task_(numFeatures, numActions),
      agent_(keeperConfig(task_, seed)), learning_(bLearn) {
    if (hiveMind) {
        throw std::invalid_argument("hiveMind (weights shared through one file) is not "
                                    "supported by the td-transfer keepers");
    }
    if (widths == nullptr) {
        throw std::invalid_argument("no tile widths (resolutions) given");
    }
    widths_.assign(widths, widths + numFeatures);
    // Records the tile coder in the agent: saves carry it, loads are checked against it.
    agent_.set_tile_coder(
        tdt::TileCoder{TDT_LAYOUT_PER_VARIABLE, TDT_KEEPAWAY_NUM_TILINGS, widths_});
    const std::string load = fileArg(loadWeightsFile);
    if (!load.empty()) {
        agent_.load_file(load);
    }
    if (learning_) {
        saveFile_ = fileArg(saveWeightsFile);
    } else {
        agent_.set_learning(false);
    }
}

SarsaKeeper::~SarsaKeeper() {
    // The framework calls shutDown; a host that only deletes the agent gets the save too.
    // A destructor must not throw: a failed save is reported on stderr.
    try {
        shutDown();
    } catch (const std::exception &e) {
        std::fprintf(stderr, "td-transfer keeper: saving the weights failed: %s\n", e.what());
    }
}

void SarsaKeeper::setEpsilon(double epsilon) { agent_.set_epsilon(epsilon); }

std::vector<double> SarsaKeeper::offsets() { return {}; }

std::vector<uint32_t> SarsaKeeper::features(const double state[]) const {
    return tdt::keepaway_features_with_widths(task_.keepers, task_.takers,
                                              TDT_KEEPAWAY_TABLE_BITS, widths_, state,
                                              widths_.size());
}

int SarsaKeeper::decide(const double state[], bool first, double reward) {
    const std::vector<uint32_t> f = features(state);
    const std::vector<double> off = offsets();
    uint32_t action = 0;
    if (!learning_) {
        action = agent_.greedy_action(f, off);
    } else if (first) {
        action = agent_.start_episode(f, off);
    } else {
        if (!(reward >= 1.0 && reward <= 4294967295.0 && std::floor(reward) == reward)) {
            throw std::invalid_argument("reward " + std::to_string(reward) +
                                        " is not a whole number of cycles >= 1");
        }
        action = agent_.step(reward, f, off, static_cast<uint32_t>(reward));
    }
    acting_ = true;
    return static_cast<int>(action);
}

int SarsaKeeper::startEpisode(double state[]) {
    if (acting_ && learning_) {
        // The framework never starts twice without an end; if a host does, the unfinished
        // episode is dropped rather than learned from with a made-up reward.
        tdt::check(tdt_agent_abort_episode(agent_.get()));
    }
    return decide(state, true, 0.0);
}

int SarsaKeeper::step(double reward, double state[]) {
    if (!acting_) {
        throw std::logic_error("step before startEpisode in this episode");
    }
    return decide(state, false, reward);
}

void SarsaKeeper::endEpisode(double reward) {
    if (!acting_) {
        return; // never acted in this episode: nothing to learn from
    }
    acting_ = false;
    if (learning_) {
        agent_.end_episode(reward);
    }
}

void SarsaKeeper::setParams(int, int) {}

void SarsaKeeper::shutDown() {
    if (saved_ || saveFile_.empty()) {
        return;
    }
    saved_ = true;
    agent_.save_file_described(saveFile_);
}

ValueAdditionKeeper::ValueAdditionKeeper(WorldModel &wm, int numFeatures, int numActions,
                                         bool bLearn, double widths[], char *loadWeightsFile,
                                         char *saveWeightsFile, bool hiveMind,
                                         const std::string &sourceFile, SourceUnits units,
                                         uint64_t seed)
    : SarsaKeeper(numFeatures, numActions, bLearn, widths, loadWeightsFile, saveWeightsFile,
                  hiveMind, seed),
      wm_(wm), scale_(units == SourceUnits::Seconds ? 10.0 : 1.0) {
    const tdt::Source source = tdt::Source::from_file(sourceFile);
    const Task src = sourceTask(source);
    transfer_ = std::make_unique<tdt::KeepawayTransfer>(source, task_.keepers, task_.takers,
                                                        src.keepers, src.takers,
                                                        TDT_METHOD_VALUE_ADDITION_MEAN, seed);
}

std::vector<double> ValueAdditionKeeper::offsets() {
    std::vector<double> pos(2 * (task_.keepers + task_.takers));
    if (!keeperPositions(wm_, static_cast<int>(task_.keepers), static_cast<int>(task_.takers),
                         pos.data())) {
        throw std::runtime_error("the world model does not know the players' positions");
    }
    std::vector<double> off = transfer_->offsets(pos.data(), pos.size());
    for (double &o : off) {
        o *= scale_;
    }
    return off;
}

} // namespace tdt_framework

extern "C" SMDPAgent *createAgent(WorldModel &wm, int numFeatures, int numActions,
                                  bool learning, double *ranges, char *loadWeightsFile,
                                  char *saveWeightsFile, bool hiveMind) {
    using namespace tdt_framework;
    try {
        uint64_t seed = 0;
        if (const char *s = std::getenv("TDT_SEED")) {
            char *end = nullptr;
            seed = std::strtoull(s, &end, 10);
            if (*s == '\0' || *end != '\0') {
                throw std::invalid_argument(std::string("TDT_SEED is not a decimal: ") + s);
            }
        }
        const char *source = std::getenv("TDT_VA_SOURCE");
        if (source == nullptr || *source == '\0') {
            return new SarsaKeeper(numFeatures, numActions, learning, ranges, loadWeightsFile,
                                   saveWeightsFile, hiveMind, seed);
        }
        SourceUnits units = SourceUnits::Cycles;
        if (const char *u = std::getenv("TDT_VA_SOURCE_UNITS")) {
            if (std::strcmp(u, "seconds") == 0) {
                units = SourceUnits::Seconds;
            } else if (std::strcmp(u, "cycles") != 0) {
                throw std::invalid_argument(std::string("TDT_VA_SOURCE_UNITS is neither "
                                                        "cycles nor seconds: ") + u);
            }
        }
        return new ValueAdditionKeeper(wm, numFeatures, numActions, learning, ranges,
                                       loadWeightsFile, saveWeightsFile, hiveMind, source,
                                       units, seed);
    } catch (const std::exception &e) {
        std::fprintf(stderr, "td-transfer createAgent: %s\n", e.what());
        return nullptr;
    }
}
