// Post-classification: a lookup in the transfer-function table resampled by cpu/transfer.cpp;
// entry i sits at value tf_lo + i / ((tf_size - 1) tf_inv_range). Through the sampler
// `transfer_tex` (which the including shader declares), or, where the shader defines
// SC_TABLE_BUFFER and kFlagTableBuffer is set, from the buffer `table` with float weights: the
// same points of the table, without the sampler's second texture fetch; or, in raycast.comp's
// storage-image variants with kFlagTableImage, from the image `table_img` (glsl/volume_image.glsl).
vec4 classify(float value) {
    float x = clamp((value - frame.tf_lo) * frame.tf_inv_range, 0.0, 1.0);
#ifdef SC_TABLE_BUFFER
    if ((kFlags & kFlagTableBuffer) != 0) {
        float p = x * (frame.tf_size - 1.0);
        int i = min(int(p), int(frame.tf_size) - 2);
        return mix(table[i], table[i + 1], p - float(i));
    }
#endif
#ifdef SC_VOLUME_IMAGE
    if ((kFlags & kFlagTableImage) != 0) return table_image_at(x);
#endif
    return textureLod(transfer_tex, (x * (frame.tf_size - 1.0) + 0.5) / frame.tf_size, 0.0);
}
