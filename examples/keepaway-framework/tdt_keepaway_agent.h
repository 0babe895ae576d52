// td-transfer keepers for the UT keepaway framework: SMDPAgent subclasses backed by the
// library's Sarsa(lambda) and Value-Addition, and the `createAgent` entry point that the
// framework's main.cc looks up in an `ext=` shared library. README.md in this directory
// says how to build them inside the framework.
#ifndef TDT_KEEPAWAY_AGENT_H
#define TDT_KEEPAWAY_AGENT_H

#include "SMDPAgent.h"

#include <td_transfer.hpp>

#include <memory>
#include <string>
#include <vector>

class WorldModel;

namespace tdt_framework {

/// The one thing Value-Addition needs from the world model: what the keeper with the ball
/// sees. Writes `2 (keepers + takers)` values, m, into `out`: `[K1.x, K1.y, K2.x, K2.y, ...,
/// T1.x, T1.y, ...]`, K1 the keeper with the ball, the other keepers and the takers sorted
/// by distance to K1 (the order of tdt_keepaway_positions and of the framework's
/// WorldModel::keeperStateVars). Returns false when the positions are not known. Defined
/// by the host side: glue_framework.cc inside the framework, glue_simulator.cc in CI.
bool keeperPositions(WorldModel &wm, int keepers, int takers, double out[]);

/// Keepaway task sizes from the framework's arguments: `numActions` keepers and
/// `(numFeatures - 4 numActions + 3) / 2` takers. Throws std::invalid_argument unless the
/// pair is one of the tasks 2v1 ... 6v5.
struct Task {
    Task(int numFeatures, int numActions);
    uint32_t keepers;
    uint32_t takers;
};

/// A drop-in for the framework's LinearSarsaAgent: the same constructor arguments and the
/// same learner (tdt_keepaway_sarsa_config: alpha 0.125, lambda 0, gamma 1, epsilon 0.01;
/// 32 one-dimensional tilings per state variable of the widths given, hashed into 2^18
/// weights), with these semantics:
/// - rewards are in cycles, as WorldModel::keeperReward gives them; a step's SMDP duration
///   is its reward (a whole number of cycles >= 1, else std::invalid_argument);
/// - `bLearn` false: greedy actions and no update (LinearSarsaAgent neither explores nor
///   learns then); true: epsilon-greedy Sarsa;
/// - `loadWeightsFile` non-empty: loaded in the constructor (a file of another task or
///   tile coder throws tdt::Error); `saveWeightsFile` non-empty and learning: saved, with
///   the tile coder recorded in the file, by shutDown() or else by the destructor;
/// - endEpisode on a keeper that never acted in the episode does nothing (the framework
///   calls it on every keeper), as LinearSarsaAgent's `lastAction != -1` guard;
/// - step before startEpisode throws std::logic_error; startEpisode while an episode runs
///   (a missed end) drops that episode's last decision unlearned;
/// - setParams does nothing, as LinearSarsaAgent::setParams;
/// - `hiveMind` (weights shared through one file by all keepers) is not supported: true
///   throws std::invalid_argument.
/// Library errors are thrown as tdt::Error (a bad state, a diverging update); createAgent
/// turns a throwing constructor into NULL.
class SarsaKeeper : public SMDPAgent {
  public:
    SarsaKeeper(int numFeatures, int numActions, bool bLearn, double widths[],
                char *loadWeightsFile, char *saveWeightsFile, bool hiveMind,
                uint64_t seed = 0);
    ~SarsaKeeper() override;
    SarsaKeeper(const SarsaKeeper &) = delete;
    SarsaKeeper &operator=(const SarsaKeeper &) = delete;

    int startEpisode(double state[]) override;
    int step(double reward, double state[]) override;
    void endEpisode(double reward) override;
    void setParams(int iCutoffEpisodes, int iStopLearningEpisodes) override;
    void shutDown() override;

    /// Sets epsilon (the framework's "learned!" policy sets 0).
    void setEpsilon(double epsilon);

  protected:
    /// Offsets added to every action's Q at a decision (none here; Value-Addition's).
    virtual std::vector<double> offsets();

    const Task task_;

  private:
    std::vector<uint32_t> features(const double state[]) const;
    int decide(const double state[], bool first, double reward);

    tdt::Agent agent_;
    std::vector<double> widths_;
    std::string saveFile_;
    bool learning_;
    bool acting_ = false;
    bool saved_ = false;
};

/// Units of a source's rewards: the drop-in keepers learn in cycles, the project's Rust
/// experiments (tdt_keepaway_* runs, examples/cpp/keepaway_smdp.cpp) in seconds, 10 cycles
/// a second, so their values are multiplied by 10 before they are added.
enum class SourceUnits { Cycles, Seconds };

/// A target keeper with Value-Addition (the paper's set-up, section 5.2): a frozen source
/// keeper of a smaller task (for example 3v2 for a 4v3 target), loaded from
/// `sourceFile` (a snapshot saved by a SarsaKeeper or any tdt_agent_save* with
/// TDT_LAYOUT_PER_VARIABLE), evaluated through every subset mapping from the target's
/// keepers and takers to the source's; at each decision the mean-Q criterion picks a
/// mapping and the source values it gives are added to the target's Q. The positions come
/// from `wm` through keeperPositions. Everything else is SarsaKeeper's.
class ValueAdditionKeeper : public SarsaKeeper {
  public:
    ValueAdditionKeeper(WorldModel &wm, int numFeatures, int numActions, bool bLearn,
                        double widths[], char *loadWeightsFile, char *saveWeightsFile,
                        bool hiveMind, const std::string &sourceFile, SourceUnits units,
                        uint64_t seed = 0);

    /// The transfer's statistics (mapping usage).
    const tdt::KeepawayTransfer &transfer() const { return *transfer_; }

  protected:
    std::vector<double> offsets() override;

  private:
    WorldModel &wm_;
    std::unique_ptr<tdt::KeepawayTransfer> transfer_;
    double scale_;
};

} // namespace tdt_framework

/// The framework's `ext=` entry point (main.cc's CreateAgent signature). `ranges` are the
/// framework's per-variable resolutions (main.cc passes them in this place). Returns a
/// ValueAdditionKeeper when the environment variable TDT_VA_SOURCE names a source file
/// (TDT_VA_SOURCE_UNITS=seconds for a source learned in seconds; cycles otherwise), a
/// SarsaKeeper otherwise; the generator seed is TDT_SEED (decimal, default 0). On an error
/// it prints the reason to stderr and returns NULL, which main.cc reports ("No agent!").
extern "C" SMDPAgent *createAgent(WorldModel &wm, int numFeatures, int numActions,
                                  bool learning, double *ranges, char *loadWeightsFile,
                                  char *saveWeightsFile, bool hiveMind);

#endif
