/* The colour stage vlsi and its lookups compile (vlsi_colour.h), on given (L, R) pairs: the
 * test builds it with rtl_model's own output defines and compares with the model's stage. */
#include "ptm_wires.h"
#include "vlsi_colour.h"

__kernel void colour_grid(__global const int *lum, __global const uchar *r, __global uchar *out,
                          __global uchar *saturated) {
    const int i = get_global_id(0);
    int ev[EV_LEN] = {0};
    out[i] = colour((long)lum[i], r[i], ev);
    saturated[i] = (uchar)ev[EV_OUT];
}
