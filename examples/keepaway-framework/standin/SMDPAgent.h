// Stand-in for the UT keepaway framework's player/SMDPAgent.h, written for td-transfer from
// the framework's documented interface so that CI can compile and run the drop-in agents
// without the framework's sources. Inside the framework, compile against its own
// player/SMDPAgent.h instead (examples/keepaway-framework/README.md): the declarations
// below are the same.
#ifndef SMDP_AGENT
#define SMDP_AGENT

#define MAX_STATE_VARS 64
#define MAX_ACTIONS 10

class SMDPAgent {
    int m_numFeatures;
    int m_numActions;

  protected:
    int getNumFeatures() { return m_numFeatures; }
    int getNumActions() { return m_numActions; }

  public:
    SMDPAgent(int numFeatures, int numActions) {
        m_numFeatures = numFeatures;
        m_numActions = numActions;
    }
    virtual ~SMDPAgent() {}

    virtual int startEpisode(double state[]) = 0;
    virtual int step(double reward, double state[]) = 0;
    virtual void endEpisode(double reward) = 0;
    virtual void setParams(int iCutoffEpisodes, int iStopLearningEpisodes) = 0;

    virtual void shutDown() {}
};

#endif
