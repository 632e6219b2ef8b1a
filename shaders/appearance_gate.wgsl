// The appearance check's gate (issue 10, part 3; CPU mirror `looks_like_water` in
// src/cpu/appearance.rs): whether a tile's candidates look like the water around it, from the
// tile sums that appearance.wgsl's `tiles` wrote. Shared, prepended by src/gpu/shader.rs to
// the pass that applies the gate, the evidence pass (evidence.wgsl), which declares
// `tile_sums`: gate_k is judged where the evidence reads damage_k, never written to the mask
// arena, which saves the gate's own dispatch (shaders/README.md).

// The rule's uniforms: the 16×16 tile grid and `appearance.*`.
struct AppearanceRule {
    tiles_x: u32,
    tiles_y: u32,
    tolerance: u32,
    reach: u32,
    min_reference: u32,
}

// Whether the candidates around tile (tx, ty) look like the water around it. Per tile,
// `tile_sums` holds the candidates' count, ΣR, ΣG, ΣB, then the water's.
fn looks_like_water(r: AppearanceRule, tx: u32, ty: u32) -> bool {
    var c = vec4<u32>(0u);
    for (var y = max(ty, 1u) - 1u; y <= min(ty + 1u, r.tiles_y - 1u); y++) {
        for (var x = max(tx, 1u) - 1u; x <= min(tx + 1u, r.tiles_x - 1u); x++) {
            let t = (y * r.tiles_x + x) * 8u;
            c += vec4<u32>(tile_sums[t], tile_sums[t + 1u], tile_sums[t + 2u], tile_sums[t + 3u]);
        }
    }
    if (c.x == 0u) {
        return true;
    }
    var w = vec4<u32>(0u);
    for (var y = max(ty, r.reach) - r.reach; y <= min(ty + r.reach, r.tiles_y - 1u); y++) {
        for (var x = max(tx, r.reach) - r.reach; x <= min(tx + r.reach, r.tiles_x - 1u); x++) {
            let t = (y * r.tiles_x + x) * 8u + 4u;
            w += vec4<u32>(tile_sums[t], tile_sums[t + 1u], tile_sums[t + 2u], tile_sums[t + 3u]);
        }
    }
    if (w.x < r.min_reference) {
        return false;
    }
    var ok = true;
    for (var i = 1u; i < 4u; i++) {
        let a = c[i] / c.x;
        let b = w[i] / w.x;
        ok = ok && max(a, b) - min(a, b) <= r.tolerance;
    }
    return ok;
}
