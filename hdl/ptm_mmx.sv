// The mmx datapath's accumulate stage and output stage (docs/datapath.md), in SystemVerilog.
//
// ptm_mmx_acc:  PMADDWD pairs + PADDD: acc = c0*W0 + ... + c5*W5 (s32; six u8 x s16
//               products stay below 2^26, so the 32-bit sum never wraps).
// ptm_mmx_out:  PACKUSWB clamps the s16 luminance to 0..255, PMULLW multiplies each
//               colour byte by it (exact in 16 bits), PSRLW 8 divides by 256, PACKUSWB packs.

module ptm_mmx_acc (
    input  logic        [7:0]  c0, c1, c2, c3, c4, c5,
    input  logic signed [15:0] w0, w1, w2, w3, w4, w5,
    output logic signed [31:0] acc
);
    // Zero-extend each byte (PUNPCKLBW with zero), multiply signed.
    function automatic logic signed [31:0] term(input logic [7:0] c, input logic signed [15:0] w);
        term = $signed({24'd0, c}) * 32'(w);
    endfunction
    assign acc = term(c0, w0) + term(c1, w1) + term(c2, w2) + term(c3, w3) + term(c4, w4) + term(c5, w5);
endmodule

module ptm_mmx_out (
    input  logic signed [15:0] lum16,
    input  logic        [7:0]  r, g, b,
    output logic        [7:0]  lum8,
    output logic        [15:0] prod_r, prod_g, prod_b,
    output logic        [7:0]  out_r, out_g, out_b
);
    assign lum8 = (lum16 < 0) ? 8'd0 : (lum16 > 255) ? 8'd255 : lum16[7:0];
    assign prod_r = {8'd0, r} * {8'd0, lum8};
    assign prod_g = {8'd0, g} * {8'd0, lum8};
    assign prod_b = {8'd0, b} * {8'd0, lum8};
    assign out_r = prod_r[15:8];
    assign out_g = prod_g[15:8];
    assign out_b = prod_b[15:8];
endmodule
