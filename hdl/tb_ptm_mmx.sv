// Reads an mmx golden-vector set with $readmemh (run in the set's directory) and checks
// every vector through ptm_mmx_acc and ptm_mmx_out. N comes from the manifest (-P).
`timescale 1ns / 1ps
module tb_ptm_mmx;
    parameter int N = 1;
    logic        [7:0]  in_coeff_0 [0:N-1], in_coeff_1 [0:N-1], in_coeff_2 [0:N-1], in_coeff_3 [0:N-1], in_coeff_4 [0:N-1], in_coeff_5 [0:N-1];
    logic        [7:0]  in_rgb_0 [0:N-1], in_rgb_1 [0:N-1], in_rgb_2 [0:N-1];
    logic        [15:0] frame_weights_0 [0:N-1], frame_weights_1 [0:N-1], frame_weights_2 [0:N-1];
    logic        [15:0] frame_weights_3 [0:N-1], frame_weights_4 [0:N-1], frame_weights_5 [0:N-1];
    logic        [31:0] exp_acc [0:N-1];
    logic        [15:0] exp_lum16 [0:N-1];
    logic        [7:0]  exp_lum8 [0:N-1];
    logic        [15:0] exp_color_product_0 [0:N-1], exp_color_product_1 [0:N-1], exp_color_product_2 [0:N-1];
    logic        [7:0]  exp_out_0 [0:N-1], exp_out_1 [0:N-1], exp_out_2 [0:N-1];

    logic        [7:0]  c0, c1, c2, c3, c4, c5, r, g, b, lum8, out_r, out_g, out_b;
    logic signed [15:0] w0, w1, w2, w3, w4, w5, lum16;
    logic signed [31:0] acc;
    logic        [15:0] prod_r, prod_g, prod_b;

    ptm_mmx_acc u_acc (.c0, .c1, .c2, .c3, .c4, .c5, .w0, .w1, .w2, .w3, .w4, .w5, .acc);
    ptm_mmx_out u_out (.lum16, .r, .g, .b, .lum8, .prod_r, .prod_g, .prod_b, .out_r, .out_g, .out_b);

    integer i, errors;
    initial begin
        $readmemh("in_coeff_0.hex", in_coeff_0); $readmemh("in_coeff_1.hex", in_coeff_1);
        $readmemh("in_coeff_2.hex", in_coeff_2); $readmemh("in_coeff_3.hex", in_coeff_3);
        $readmemh("in_coeff_4.hex", in_coeff_4); $readmemh("in_coeff_5.hex", in_coeff_5);
        $readmemh("in_rgb_0.hex", in_rgb_0); $readmemh("in_rgb_1.hex", in_rgb_1); $readmemh("in_rgb_2.hex", in_rgb_2);
        $readmemh("frame_weights_0.hex", frame_weights_0); $readmemh("frame_weights_1.hex", frame_weights_1);
        $readmemh("frame_weights_2.hex", frame_weights_2); $readmemh("frame_weights_3.hex", frame_weights_3);
        $readmemh("frame_weights_4.hex", frame_weights_4); $readmemh("frame_weights_5.hex", frame_weights_5);
        $readmemh("exp_acc.hex", exp_acc); $readmemh("exp_lum16.hex", exp_lum16); $readmemh("exp_lum8.hex", exp_lum8);
        $readmemh("exp_color_product_0.hex", exp_color_product_0);
        $readmemh("exp_color_product_1.hex", exp_color_product_1);
        $readmemh("exp_color_product_2.hex", exp_color_product_2);
        $readmemh("exp_out_0.hex", exp_out_0); $readmemh("exp_out_1.hex", exp_out_1); $readmemh("exp_out_2.hex", exp_out_2);
        errors = 0;
        for (i = 0; i < N; i = i + 1) begin
            c0 = in_coeff_0[i]; c1 = in_coeff_1[i]; c2 = in_coeff_2[i];
            c3 = in_coeff_3[i]; c4 = in_coeff_4[i]; c5 = in_coeff_5[i];
            w0 = frame_weights_0[i]; w1 = frame_weights_1[i]; w2 = frame_weights_2[i];
            w3 = frame_weights_3[i]; w4 = frame_weights_4[i]; w5 = frame_weights_5[i];
            lum16 = exp_lum16[i]; r = in_rgb_0[i]; g = in_rgb_1[i]; b = in_rgb_2[i];
            #1;
            if (acc !== exp_acc[i] || lum8 !== exp_lum8[i] || prod_r !== exp_color_product_0[i]
                || prod_g !== exp_color_product_1[i] || prod_b !== exp_color_product_2[i]
                || out_r !== exp_out_0[i] || out_g !== exp_out_1[i] || out_b !== exp_out_2[i]) begin
                if (errors < 5)
                    $display("MISMATCH vector %0d: acc %h (expected %h) lum8 %h (%h) out %h %h %h (%h %h %h)", i, acc,
                             exp_acc[i], lum8, exp_lum8[i], out_r, out_g, out_b, exp_out_0[i], exp_out_1[i], exp_out_2[i]);
                errors = errors + 1;
            end
        end
        if (errors == 0) $display("PASS %0d vectors", N);
        else $display("FAIL %0d of %0d vectors", errors, N);
        $finish;
    end
endmodule
