/* mmx's colour stage, also mmx16's (docs/datapath.md, "mmx"). */

/* PMULLW + PSRLW 8 + PACKUSWB: exact below 2^16, never saturates; 16-bit lanes as in MMX. */
inline uchar mmx_colour(int lum8, uchar r) { return (uchar)(((ushort)r * (ushort)lum8) >> 8); }
