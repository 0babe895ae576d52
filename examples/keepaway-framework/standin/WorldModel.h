// Stand-in for the framework's WorldModel in CI: the one thing the drop-in agents need of
// a world model is the positions of tdt_keepaway_positions.h's keeperPositions, and here a
// "world model" is a keeper's view of the project's keepaway simulator. Inside the
// framework the real player/WorldModel.h is used instead, with glue_framework.cc.
#ifndef TDT_STANDIN_WORLD_MODEL
#define TDT_STANDIN_WORLD_MODEL

#include <td_transfer.h>

class WorldModel {
  public:
    WorldModel(tdt_keepaway *sim, uint32_t keeper) : sim_(sim), keeper_(keeper) {}
    tdt_keepaway *sim() const { return sim_; }
    uint32_t keeper() const { return keeper_; }

  private:
    tdt_keepaway *sim_;
    uint32_t keeper_;
};

#endif
