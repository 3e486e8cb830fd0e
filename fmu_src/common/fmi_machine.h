/* The state-machine guard of an FMI layer, written once for every FMI version.
 *
 * A layer numbers the states of its standard's state machine as bits (one bit a state),
 * names its interfaces (FMI 2.0: Model Exchange, Co-Simulation; FMI 3.0 adds Scheduled
 * Execution), and describes every entry point that takes an instance by one row of a table
 * of EntryRule: for each interface, the mask of the states in which the standard allows the
 * call (0: the function is not part of that interface). Every such entry point starts by
 * asking machine_allows(); when it refuses, machine_refusal() says why, naming the
 * function, the state and, for a function of another interface, that interface.
 *
 * Nothing here knows FMI 2.0: an FMI 3.0 layer brings its own states and table. */
#ifndef SPINTETHER_FMI_MACHINE_H
#define SPINTETHER_FMI_MACHINE_H

#include <stddef.h>
#include <stdio.h>

#define MACHINE_MAX_INTERFACES 3

typedef struct EntryRule {
    const char *name;                           /* e.g. "fmi2DoStep" */
    unsigned allowed[MACHINE_MAX_INTERFACES];   /* state bits, per interface */
} EntryRule;

typedef struct Machine {
    const EntryRule *rules;             /* indexed by the layer's entry-point numbers */
    int n_rules;
    const char *const *state_names;     /* indexed by the bit number of a state */
    int n_states;
    const char *const *interface_names; /* indexed by the interface numbers */
    int n_interfaces;
} Machine;

/* The name of a state (one bit). */
static inline const char *machine_state_name(const Machine *m, unsigned state)
{
    for (int k = 0; k < m->n_states; k++)
        if (state == 1u << k) return m->state_names[k];
    return "?";
}

/* 1 if entry point `fn` may be called in `state` by an instance of `interface`. */
static inline int machine_allows(const Machine *m, int fn, int interface, unsigned state)
{
    if (fn < 0 || fn >= m->n_rules || interface < 0 || interface >= m->n_interfaces) return 0;
    return (m->rules[fn].allowed[interface] & state) != 0;
}

/* Why `fn` is refused: "<function>: not allowed in state <state>", and for a function
 * that is not part of the instance's interface "(a <interface> function; this is a
 * <interface> instance)". */
static inline void machine_refusal(const Machine *m, int fn, int interface, unsigned state,
                                   char *out, size_t size)
{
    const EntryRule *rule = &m->rules[fn];
    const int known = interface >= 0 && interface < m->n_interfaces;
    int n = snprintf(out, size, "%s: not allowed in state %s", rule->name,
                     machine_state_name(m, state));
    if (!known || rule->allowed[interface] != 0 || n < 0 || (size_t)n >= size) return;
    const char *owner = NULL;
    for (int k = 0; k < m->n_interfaces && !owner; k++)
        if (rule->allowed[k] != 0) owner = m->interface_names[k];
    if (owner)
        snprintf(out + n, size - (size_t)n, " (a %s function; this is a %s instance)", owner,
                 m->interface_names[interface]);
}

#endif
