// Post-classification: a lookup in the transfer-function table `transfer_tex` (which the including
// shader declares) resampled by cpu/transfer.cpp; entry i sits at value
// tf_lo + i / ((tf_size - 1) tf_inv_range).
vec4 classify(float value) {
    float x = clamp((value - frame.tf_lo) * frame.tf_inv_range, 0.0, 1.0);
    return textureLod(transfer_tex, (x * (frame.tf_size - 1.0) + 0.5) / frame.tf_size, 0.0);
}
