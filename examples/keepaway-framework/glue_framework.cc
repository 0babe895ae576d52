// keeperPositions inside the UT keepaway framework: the glue between its WorldModel and
// the td-transfer keepers (built into the ext= library with the framework's headers, see
// README.md; CI compiles glue_simulator.cc instead). It orders the players as
// WorldModel::keeperStateVars does: the teammate closest to the ball is K1, the keepers
// and the takers are sorted by their distance to K1.
#include "WorldModel.h"
#include "tdt_keepaway_agent.h"

bool tdt_framework::keeperPositions(WorldModel &wm, int keepers, int takers, double out[]) {
    const ObjectT holder = wm.getClosestInSetTo(OBJECT_SET_TEAMMATES, OBJECT_BALL);
    if (!SoccerTypes::isTeammate(holder) || keepers > 6 || takers > 5) {
        return false;
    }
    ObjectT k[6];
    ObjectT t[5];
    for (int i = 0; i < keepers; i++) {
        k[i] = SoccerTypes::getTeammateObjectFromIndex(i);
    }
    for (int j = 0; j < takers; j++) {
        t[j] = SoccerTypes::getOpponentObjectFromIndex(j);
    }
    if (!wm.sortClosestTo(k, keepers, holder) || !wm.sortClosestTo(t, takers, holder)) {
        return false;
    }
    for (int i = 0; i < keepers + takers; i++) {
        const VecPosition p = wm.getGlobalPosition(i < keepers ? k[i] : t[i - keepers]);
        out[2 * i] = p.getX();
        out[2 * i + 1] = p.getY();
    }
    return true;
}
