/* The datapath a kernel is built for: the shared wire operations, then the
 * architecture's header, named by the host in -DARCH_HEADER (from
 * rtl_model.arch: adding an architecture adds a header, not a branch here).
 *
 * Every architecture header defines, for the kernels:
 *   luminance(...) and LUMINANCE_AT(p)  the luminance wire of the texel at p
 *   colour_lum(lum, ev)                 once per texel: what the colour stage multiplies by
 *   colour(lc, r, ev)                   one output channel of an LRGB texel
 *   channel_out(lum, ev)                one output channel of an RGB PTM
 *   lum_t, colour_t                     the types of those two values
 *   TEXEL_LIGHT                         1 where the light arrives per texel (then TEXEL_TERMS)
 */
#include "ptm_wires.h"
#define PTM_STR(x) #x
#define PTM_XSTR(x) PTM_STR(x)
#include PTM_XSTR(ARCH_HEADER)
