/*
 * Mountain Car 2D -> 3D transfer through the C API of td-transfer.
 *
 * Trains a Mountain Car 2D source agent (recording the tiles it visits, with the task's
 * observation box), saves it to a file (snapshot format version 2), loads it back as a
 * frozen source Q-function, then learns Mountain Car 3D with Value-Addition (mean
 * criterion) over the paper's pool of seven mappings under a reading of Algorithm 1, and
 * prints both learning curves and how often each mapping was chosen (Fachantidis et al.,
 * SETN 2014, Sec. 5.1, Fig. 2, Table 2).
 *
 * Usage: mc_transfer [source_episodes=50] [target_episodes=30] [seed=1] [file=mc2d_source.tdtq]
 *                    [start=negative-infinity] [recognition=none] [ties=first]
 *
 * start is zero or negative-infinity, recognition none, in-source-bounds or visited, ties
 * first or random (td_transfer::reading); an unknown name exits with status 2 and the
 * library's message, which lists the valid names.
 *
 * The pool is written out below with the C API's tdt_index_mapping (it is the table of
 * td_transfer::mountain_car::mapping_pool; a Rust test checks that the two agree).
 */
#include "td_transfer.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>

#define TILINGS 14u
#define TABLE_BITS 20u

/* Aborts the program with the status and the last error's text unless `call` succeeds. */
#define CHECK(call)                                                                        \
    do {                                                                                   \
        tdt_status check_status_ = (call);                                                 \
        if (check_status_ != TDT_STATUS_OK) {                                              \
            fail(#call, check_status_);                                                    \
        }                                                                                  \
    } while (0)

static void fail(const char *what, tdt_status status) {
    char text[TDT_MESSAGE_MAX];
    char detail[TDT_MESSAGE_MAX];
    if (tdt_status_message((uint32_t)status, text, sizeof text, NULL) != TDT_STATUS_OK) {
        text[0] = '\0';
    }
    if (tdt_last_error_message(detail, sizeof detail, NULL) != TDT_STATUS_OK) {
        detail[0] = '\0';
    }
    fprintf(stderr, "%s failed: status %d (%s): %s\n", what, (int)status, text, detail);
    exit(1);
}

/* The paper's seven MC3D -> MC2D mappings, in Table 2's order. MC3D state [x, y, vx, vy],
 * actions Neutral, West, East, South, North; MC2D state [x, vx], actions Left 0,
 * Neutral 1, Right 2. */
#define POOL 7
#define U TDT_UNMAPPED
static const uint32_t STATE_FROM[POOL][2] = {
    {0, 2}, /* 0 intuitive (Table 1): x <- x, vx <- vx */
    {1, 3}, /* 1 intuitive: x <- y, vx <- vy */
    {0, 3}, /* 2 intuitive: x <- x, vx <- vy */
    {1, 2}, /* 3 intuitive: x <- y, vx <- vx */
    {2, 0}, /* 4 intuitive actions, not states */
    {0, 2}, /* 5 intuitive states, not actions */
    {3, 0}, /* 6 neither */
};
static const int32_t ACTION_TO[POOL][5] = {
    {1, 0, 2, U, U}, {1, U, U, 0, 2}, {1, 0, 2, U, U}, {1, U, U, 0, 2},
    {1, 0, 2, U, U}, {0, 2, 1, U, U}, {2, 1, U, U, 0},
};
static const char *const KINDS[POOL] = {
    "intuitive",         "intuitive",        "intuitive",    "intuitive",
    "intuitive actions", "intuitive states", "not intuitive",
};

/* One episode: at every decision the transfer offsets (if any) first, then the features,
 * then the agent; the order of the Rust experiments, so a seed gives their numbers. */
static uint32_t run_episode(tdt_mountain_car *env, tdt_agent *agent, tdt_transfer *transfer) {
    size_t len = 0;
    uint32_t actions = 0;
    CHECK(tdt_mountain_car_shape(env, &len, &actions));
    double state[4], scaled[4], offsets[5];
    uint32_t features[5 * TILINGS];
    const size_t n_features = (size_t)actions * TILINGS;
    const double *off = transfer != NULL ? offsets : NULL;

    CHECK(tdt_mountain_car_reset(env, state, len));
    if (transfer != NULL) {
        CHECK(tdt_transfer_offsets(transfer, agent, state, len, offsets, actions, NULL));
    }
    CHECK(tdt_mountain_car_tile_inputs(env, state, len, scaled, len));
    CHECK(tdt_action_tiles_hashed(TABLE_BITS, TILINGS, scaled, len, actions, features, n_features));
    uint32_t action = 0;
    CHECK(tdt_agent_start_episode(agent, features, n_features, off, actions, &action));
    for (uint32_t steps = 1;; ++steps) {
        tdt_mc_transition t;
        CHECK(tdt_mountain_car_step(env, action, state, len, &t));
        if (t.terminated) {
            CHECK(tdt_agent_end_episode(agent, t.reward));
            return steps;
        }
        if (transfer != NULL) {
            CHECK(tdt_transfer_offsets(transfer, agent, state, len, offsets, actions, NULL));
        }
        CHECK(tdt_mountain_car_tile_inputs(env, state, len, scaled, len));
        CHECK(tdt_action_tiles_hashed(TABLE_BITS, TILINGS, scaled, len, actions, features,
                                      n_features));
        if (t.truncated) {
            CHECK(tdt_agent_truncate_episode(agent, t.reward, 1, features, n_features, off,
                                             actions));
            return steps;
        }
        CHECK(tdt_agent_step(agent, t.reward, 1, features, n_features, off, actions, &action));
    }
}

static unsigned long arg(int argc, char **argv, int i, unsigned long fallback) {
    return argc > i ? strtoul(argv[i], NULL, 10) : fallback;
}

int main(int argc, char **argv) {
    const unsigned long source_episodes = arg(argc, argv, 1, 50);
    const unsigned long target_episodes = arg(argc, argv, 2, 30);
    const uint64_t seed = (uint64_t)arg(argc, argv, 3, 1);
    const char *path = argc > 4 ? argv[4] : "mc2d_source.tdtq";
    const char *start = argc > 5 ? argv[5] : "negative-infinity";
    const char *recognition = argc > 6 ? argv[6] : "none";
    const char *ties = argc > 7 ? argv[7] : "first";
    printf("td-transfer %s: MC2D -> MC3D, Value-Addition (mean), seed %" PRIu64
           ", reading %s/%s/%s\n",
           tdt_version(), seed, start, recognition, ties);

    /* Source: MC2D with the paper's settings. */
    tdt_sarsa_config config;
    CHECK(tdt_sarsa_config_init(3, TILINGS, &config));
    config.table_bits = TABLE_BITS;
    config.seed = seed;
    tdt_agent *source_agent = NULL;
    CHECK(tdt_agent_new(&config, &source_agent));
    tdt_mountain_car *mc2d = NULL;
    CHECK(tdt_mountain_car_new(2, TDT_MC_PAPER_MAX_STEPS, &mc2d));
    /* What recognition needs: the task's box and the tiles the training visits. */
    double low[2], high[2];
    CHECK(tdt_mountain_car_observation_box(mc2d, low, high, 2));
    CHECK(tdt_agent_set_observation_box(source_agent, low, high, 2));
    CHECK(tdt_agent_record_visits(source_agent, true));
    printf("source curve (episode steps):");
    for (unsigned long e = 0; e < source_episodes; ++e) {
        printf(" %" PRIu32, run_episode(mc2d, source_agent, NULL));
    }
    printf("\n");
    size_t visited = 0;
    CHECK(tdt_agent_visited_weights(source_agent, &visited));
    printf("source visited %zu of %lu weights\n", visited, 1ul << TABLE_BITS);

    const double widths[2] = {TDT_MC_POSITION_TILE_WIDTH, TDT_MC_VELOCITY_TILE_WIDTH};
    CHECK(tdt_agent_save_file(source_agent, TDT_LAYOUT_JOINT, TILINGS, widths, 2, path));
    tdt_agent_free(source_agent);
    tdt_mountain_car_free(mc2d);

    tdt_source *source = NULL;
    CHECK(tdt_source_from_file(path, &source));
    printf("source saved to and loaded from %s\n", path);

    tdt_index_mapping pool[POOL];
    for (size_t i = 0; i < POOL; ++i) {
        pool[i].state_from = STATE_FROM[i];
        pool[i].state_from_len = 2;
        pool[i].action_to = ACTION_TO[i];
        pool[i].action_to_len = 5;
    }
    tdt_transfer *transfer = NULL;
    CHECK(tdt_transfer_new(TDT_METHOD_VALUE_ADDITION_MEAN, 0, source, 4, pool, POOL, seed,
                           &transfer));
    bool can = false;
    CHECK(tdt_source_can_recognize(source, "visited", &can));
    if (!can) {
        fprintf(stderr, "the saved source lost its visit map\n");
        return 1;
    }
    tdt_source_free(source); /* the transfer keeps its own copy */
    tdt_status reading = tdt_transfer_set_reading(transfer, start, recognition, ties);
    if (reading == TDT_STATUS_INVALID_PARAMETER) {
        char detail[TDT_MESSAGE_MAX];
        CHECK(tdt_last_error_message(detail, sizeof detail, NULL));
        fprintf(stderr, "mc_transfer: %s\n", detail);
        tdt_transfer_free(transfer);
        remove(path);
        return 2;
    }
    CHECK(reading);

    /* Target: MC3D, alpha 0.2, otherwise as the source. */
    CHECK(tdt_sarsa_config_init(5, TILINGS, &config));
    config.alpha = 0.2;
    config.table_bits = TABLE_BITS;
    config.seed = seed + 1;
    tdt_agent *target = NULL;
    CHECK(tdt_agent_new(&config, &target));
    tdt_mountain_car *mc3d = NULL;
    CHECK(tdt_mountain_car_new(3, TDT_MC_PAPER_MAX_STEPS, &mc3d));
    printf("target learning curve (episode steps):\n");
    for (unsigned long e = 0; e < target_episodes; ++e) {
        printf("  episode %3lu: %" PRIu32 "\n", e + 1, run_episode(mc3d, target, transfer));
    }

    uint64_t decisions = 0, unrecognized = 0;
    CHECK(tdt_transfer_usage_decisions(transfer, &decisions));
    CHECK(tdt_transfer_usage_unrecognized(transfer, &unrecognized));
    printf("mapping usage over %" PRIu64 " decisions (%" PRIu64
           " with no mapping recognized):\n",
           decisions, unrecognized);
    for (size_t i = 0; i < POOL; ++i) {
        double share = 0.0, mean[4] = {0.0, 0.0, 0.0, 0.0};
        bool chosen = false;
        CHECK(tdt_transfer_usage_share(transfer, i, &share));
        CHECK(tdt_transfer_usage_mean_state(transfer, i, mean, 4, &chosen));
        printf("  mapping %zu (%-17s): %6.2f%%", i, KINDS[i], 100.0 * share);
        if (chosen) {
            printf("  mean state [%.3f, %.3f, %.4f, %.4f]", mean[0], mean[1], mean[2], mean[3]);
        }
        printf("\n");
    }

    tdt_transfer_free(transfer);
    tdt_agent_free(target);
    tdt_mountain_car_free(mc3d);
    tdt_agent_free(NULL); /* does nothing */
    remove(path);
    return 0;
}
