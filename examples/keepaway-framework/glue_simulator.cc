// keeperPositions for CI's stand-in WorldModel: the project's simulator already orders the
// positions as the framework's keeperStateVars does (tdt_keepaway_positions).
#include "WorldModel.h"
#include "tdt_keepaway_agent.h"

bool tdt_framework::keeperPositions(WorldModel &wm, int keepers, int takers, double out[]) {
    const size_t n = 2 * static_cast<size_t>(keepers + takers);
    return tdt_keepaway_positions(wm.sim(), wm.keeper(), out, n) == TDT_STATUS_OK;
}
