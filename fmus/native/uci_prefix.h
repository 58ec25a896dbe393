/* Source-code FMUs (FMI 2.0 section 2.1.1): a host that links several FMUs' sources into one binary sets
 * FMI2_FUNCTION_PREFIX; the fmi2 functions then carry it (fmi2Functions.h) and so does every function and
 * table one of these files shares with another (this list), so two of our FMUs' sources link together.
 * Everything else in the sources is static. tests/test_fmi_conformance.py checks that a two-prefix build
 * defines no global symbol without its prefix. */
#ifndef UCI_PREFIX_H
#define UCI_PREFIX_H

#ifdef FMI2_FUNCTION_PREFIX
#define UCI_PASTE_(a, b) a##b
#define UCI_PASTE(a, b) UCI_PASTE_(a, b)
#define UCI_NAME(name) UCI_PASTE(FMI2_FUNCTION_PREFIX, name)
/* uci_resource.c */
#define uci_resource_load UCI_NAME(uci_resource_load)
#define uci_resource_free UCI_NAME(uci_resource_free)
#define uci_find UCI_NAME(uci_find)
#define uci_count_of UCI_NAME(uci_count_of)
#define uci_f64 UCI_NAME(uci_f64)
#define uci_text UCI_NAME(uci_text)
#define uci_split UCI_NAME(uci_split)
#define uci_index_of UCI_NAME(uci_index_of)
/* uci_linalg.c */
#define uci_lu_solve UCI_NAME(uci_lu_solve)
#define uci_symmetric_eigen UCI_NAME(uci_symmetric_eigen)
/* uci_component.c */
#define uci_component_init UCI_NAME(uci_component_init)
#define uci_component_free UCI_NAME(uci_component_free)
#define uci_set_tunable UCI_NAME(uci_set_tunable)
#define uci_set_load UCI_NAME(uci_set_load)
#define uci_set_variants UCI_NAME(uci_set_variants)
#define uci_line UCI_NAME(uci_line)
#define uci_loss_scale_problem UCI_NAME(uci_loss_scale_problem)
/* the kinds: uci_reduced.c, uci_bushing.c, uci_table.c */
#define uci_reduced_kind UCI_NAME(uci_reduced_kind)
#define uci_bushing_kind UCI_NAME(uci_bushing_kind)
#define uci_table_kind UCI_NAME(uci_table_kind)
#endif

#endif
