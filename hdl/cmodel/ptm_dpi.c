/* ptm_dpi.c: the C reference model (ptm_model.c) as a SystemVerilog DPI-C function, for one datapath
 * config (ptm_config.h, written by ptmsim: hdl generate --c-model). In SystemVerilog:
 *
 *   import "DPI-C" function int ptm_model_texel(input longint in_values[N_IN], output longint out_values[N_OUT]);
 *
 * in_values: one texel's inputs in ptm_model.h's order; out_values: every texel wire of the wire table in
 * order, lanes flattened (the port map's exp_* ports, as golden.expected_stages names them). Returns how
 * many values it wrote. Fixed-size unpacked arrays of longint pass as pointers to their first element
 * (IEEE 1800-2017, H.7.5), so no svdpi.h call is needed. */
#include <stdint.h>
#include "ptm_model.h"
#include "ptm_config.h"

static const ptm_config CONFIG = PTM_CONFIG_INIT;

#ifdef __cplusplus  /* Verilator compiles a bench's C files as C++: the function keeps its C name */
extern "C" int ptm_model_texel(const long long *in_values, long long *out_values);
#endif

int ptm_model_texel(const long long *in_values, long long *out_values) {
    int64_t in[32], out[64];
    int i, n_in = ptm_inputs(&CONFIG), n;
    for (i = 0; i < n_in; i++) in[i] = (int64_t)in_values[i];
    n = ptm_texel(&CONFIG, in, out);
    for (i = 0; i < n; i++) out_values[i] = (long long)out[i];
    return n;
}
