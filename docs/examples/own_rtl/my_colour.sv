// A user's own RTL: mmx's colour stage written by hand, with its own port names and one register.
// The cocotb test beside it checks it against a golden set of `ptmsim golden generate --datapath mmx`.
`timescale 1ns / 1ps
module my_colour (
    input  logic              clk,
    input  logic signed [15:0] lum16,   // the s16 luminance (golden file exp_lum16.hex)
    input  logic        [7:0]  r, g, b, // the texel's colour (in_rgb_0..2.hex)
    output logic        [7:0]  out_r, out_g, out_b
);
    logic [7:0] l8;
    assign l8 = lum16 < 0 ? 8'd0 : (lum16 > 16'sd255 ? 8'd255 : lum16[7:0]);  // PACKUSWB
    logic [15:0] pr, pg, pb;
    assign pr = {8'd0, r} * {8'd0, l8};  // PMULLW: exact, below 2^16
    assign pg = {8'd0, g} * {8'd0, l8};
    assign pb = {8'd0, b} * {8'd0, l8};
    always_ff @(posedge clk) begin       // PSRLW 8, PACKUSWB
        out_r <= pr[15:8];
        out_g <= pg[15:8];
        out_b <= pb[15:8];
    end
endmodule
