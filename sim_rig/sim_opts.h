/* Option tables for the programs around the sim rig (hyq-sim, hyq-trial): one entry per long
 * option, {name, type, where its value goes, default, range, unit, help, JSON key}. The same
 * table drives getopt, --help, --list-options (the table as JSON, for hyq-campaign) and the
 * values recorded in a result's JSON.
 *
 * sim_opt_domain[] is the trial's physical domain (friction, payload, platform yaw, sensor
 * noise, valve lag, contact), fields of hyq_sim_config_t: hyq-sim and hyq-trial both take it,
 * so the names, ranges and JSON keys are the same in both. Each program adds a table of its own
 * options (offsets into its own struct). Nothing here reaches the controller: these are the
 * simulated world's parameters. */
#ifndef HYQ_SIM_OPTS_H
#define HYQ_SIM_OPTS_H

#include <stddef.h>
#include <stdio.h>

#include "sim_rig/jw.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    SIM_OPT_NUMBER, /* double */
    SIM_OPT_INT,    /* int */
    SIM_OPT_I64,    /* int64_t */
    SIM_OPT_U64,    /* uint64_t (a seed; a leading '-' is refused) */
    SIM_OPT_ONOFF,  /* int: "on"/"1" -> 1, "off"/"0" -> 0 */
    SIM_OPT_STRING, /* const char *, pointing into argv */
    SIM_OPT_FLAG,   /* int, set to 1; takes no value */
    SIM_OPT_ACTION, /* takes no value, stores nothing: sim_opt_parse returns its action code */
} sim_opt_type_t;

/* Bounds: inclusive unless flagged open. */
enum { SIM_OPT_MIN_OPEN = 1, SIM_OPT_MAX_OPEN = 2 };

#define SIM_OPT_NO_OFFSET ((size_t)-1)

typedef struct {
    const char *name; /* long option, without the dashes */
    sim_opt_type_t type;
    size_t offset;    /* of the value in the group's struct (SIM_OPT_NO_OFFSET: none) */
    double def;       /* default (NUMBER, INT, I64, U64, ONOFF); NAN: none to show */
    double min, max;  /* accepted values (NUMBER, INT, I64, U64); +-INFINITY: unbounded */
    int bounds;       /* SIM_OPT_MIN_OPEN | SIM_OPT_MAX_OPEN */
    const char *unit; /* the value's metavariable in --help: a unit (M, KG, DEG, N/M) or a word */
    const char *help; /* one sentence, no default or range (those are printed from the table) */
    const char *json; /* key of the value in the result JSON, NULL: not recorded */
    int action;       /* SIM_OPT_ACTION: the code sim_opt_parse returns (> 0) */
} sim_opt_t;

typedef struct {
    const sim_opt_t *opts;
    size_t n;
    void *base;           /* the struct the offsets point into (NULL if none has an offset) */
    unsigned char *given; /* NULL, or n flags: set for each option given on the command line */
    const char *title;    /* heading of the group in --help, NULL: none */
} sim_opt_group_t;

/* The physical domain (fields of hyq_sim_config_t; defaults = hyq_sim_config_default()). */
extern const sim_opt_t sim_opt_domain[];
extern const size_t sim_opt_domain_n;

/* The rig's terrain, start and timing as hyq-sim takes them (fields of hyq_sim_config_t,
 * defaults = hyq_sim_config_default()); hyq-trial has its own obstacle options. */
extern const sim_opt_t sim_opt_rig[];
extern const size_t sim_opt_rig_n;

/* Index of the option called name in opts, or -1. */
int sim_opt_find(const sim_opt_t *opts, size_t n, const char *name);

/* The most options all groups of one program may have together. */
#define SIM_OPT_MAX 128

/* 0 if the tables are consistent (names unique over all groups, a default inside its range, a
 * unit for every value, JSON keys unique, actions > 0 and without storage); else -1 and msg
 * names the entry. */
int sim_opt_check(const sim_opt_group_t *groups, size_t n_groups, char *msg, size_t msg_len);

/* Writes each entry's default into its group's struct (entries with storage and a default;
 * STRING: NULL, FLAG: 0). */
void sim_opt_set_defaults(const sim_opt_group_t *group);

/* Parses argv (long options, getopt_long; and -h for an action called "help"). Returns 0 when every
 * option parsed, the action code of the first ACTION option met (the caller prints help or the list
 * and exits), or -1 after a message on stderr naming the option ("PROG: bad value for --friction:
 * '9' (a number in [0, 3])"; unknown options, missing values, positional arguments). Values are
 * stored as they are parsed; on -1 the structs may be partly changed (the caller exits). */
int sim_opt_parse(const char *prog, const sim_opt_group_t *groups, size_t n_groups, int argc,
                  char **argv);

/* Parses one value for one entry into base; 0, or -1 and why in msg ("a number in [0, 3]"). */
int sim_opt_parse_value(const sim_opt_t *o, const char *arg, void *base, char *msg, size_t msg_len);

/* --help: per group its title, then one line per option "  --name UNIT  help (default D;
 * range)", wrapped with continuation lines indented under the help. */
void sim_opt_print_help(FILE *f, const sim_opt_group_t *groups, size_t n_groups);

/* --list-options: a JSON array, one object per option: name, type (number, int, choice,
 * string, flag), choices, default, min, max (min_open/max_open when open), unit, help, json
 * (the result's key), group. Returns 0, or -1 on a write error. */
int sim_opt_print_list(FILE *f, const sim_opt_group_t *groups, size_t n_groups);

/* The recorded values of a table (entries with a json key) as members of the object being
 * written: "friction_mu": 0.8, "payload_kg": 0, ... Numbers are written so that they read back
 * to the same double. */
void sim_opt_values_jw(const sim_opt_t *opts, size_t n, const void *base, jw_t *w);

/* Shortest text that reads back to the same double (at most 17 significant digits). */
void sim_opt_format_number(double v, char *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif
