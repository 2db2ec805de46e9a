/* A plant on Horns Rev 1 in Cyclone DDS's C API, for tests/python/test_secure_interop.py: it
 * publishes wind and turbine states (all 80 turbines aligned) four times a second and prints
 * each setpoints message it reads as "setpoints N MAX_ABS_OFFSET". Security, if any, comes
 * from the configuration in CYCLONEDDS_URI; with it on, every entity below must be permitted.
 *
 *   secure_peer DOMAIN SECONDS STEERING
 *
 * It exits 0 after STEERING setpoints with a non-zero offset, 1 when SECONDS pass first, and
 * 2 when DDS refuses an entity (an access-control refusal, for one). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "dds/dds.h"
#include "wakesteer_msgs.h"

#define TURBINES 80

static dds_entity_t checked(dds_entity_t e, const char *what) {
    if (e < 0) {
        printf("refused %s: %s\n", what, dds_strretcode(-e));
        fflush(stdout);
        exit(2);
    }
    return e;
}

static dds_entity_t topic(dds_entity_t dp, const dds_topic_descriptor_t *desc, const char *name) {
    return checked(dds_create_topic(dp, desc, name, NULL, NULL), name);
}

static dds_qos_t *qos(int32_t depth, int transient_local) {
    dds_qos_t *q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_durability(q, transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
    /* ROS 2 and rustdds speak XCDR1. */
    dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
    dds_qset_data_representation(q, 1, &xcdr1);
    return q;
}

static std_msgs_msg_dds__Header_ header_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    std_msgs_msg_dds__Header_ h = {{(int32_t)ts.tv_sec, (uint32_t)ts.tv_nsec}, ""};
    return h;
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: secure_peer DOMAIN SECONDS STEERING\n");
        return 2;
    }
    dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
    double seconds = atof(argv[2]);
    int steering_wanted = atoi(argv[3]);

    dds_entity_t dp = checked(dds_create_participant(domain, NULL, NULL), "participant");
    dds_qos_t *q10 = qos(10, 0), *q1 = qos(1, 1);
    dds_entity_t wind_w = checked(
        dds_create_writer(dp, topic(dp, &wakesteer_msgs_msg_dds__WindCondition__desc, "rt/wind_farm/wind_condition"), q10, NULL),
        "wind writer");
    dds_entity_t states_w = checked(
        dds_create_writer(dp, topic(dp, &wakesteer_msgs_msg_dds__TurbineStates__desc, "rt/wind_farm/turbine_states"), q10, NULL),
        "turbine states writer");
    dds_entity_t sp_r = checked(
        dds_create_reader(dp, topic(dp, &wakesteer_msgs_msg_dds__YawSetpoints__desc, "rt/wind_farm/yaw_setpoints"), q1, NULL),
        "setpoints reader");

    char ids[TURBINES][8];
    wakesteer_msgs_msg_dds__TurbineState_ turbines[TURBINES];
    for (int i = 0; i < TURBINES; i++) {
        snprintf(ids[i], sizeof ids[i], "WT%02d", i + 1);
        wakesteer_msgs_msg_dds__TurbineState_ t = {ids[i], true, 0.0, 1e5, NAN};
        turbines[i] = t;
    }

    int steering = 0;
    for (double waited = 0.0; waited < seconds; waited += 0.25) {
        wakesteer_msgs_msg_dds__WindCondition_ wind = {header_now(), 8.0, 270.0, 0.06};
        dds_write(wind_w, &wind);
        wakesteer_msgs_msg_dds__TurbineStates_ states = {header_now(), {TURBINES, TURBINES, turbines, false}};
        dds_write(states_w, &states);

        void *samples[4] = {NULL};
        dds_sample_info_t infos[4];
        int32_t n = dds_take(sp_r, samples, infos, 4, 4);
        for (int32_t k = 0; k < n; k++) {
            if (!infos[k].valid_data)
                continue;
            const wakesteer_msgs_msg_dds__YawSetpoints_ *sp = samples[k];
            double most = 0.0;
            for (uint32_t i = 0; i < sp->yaw_offset._length; i++)
                most = fmax(most, fabs(sp->yaw_offset._buffer[i]));
            printf("setpoints %u %.3f\n", sp->turbine_ids._length, most);
            fflush(stdout);
            steering += most > 0.0;
        }
        if (n > 0)
            dds_return_loan(sp_r, samples, n);
        if (steering >= steering_wanted)
            break;
        dds_sleepfor(DDS_MSECS(250));
    }
    dds_delete_qos(q10);
    dds_delete_qos(q1);
    dds_delete(dp);
    return steering >= steering_wanted ? 0 : 1;
}
