// Reading binary masks from the `masks` arena with replicated borders, and the binary
// median (METHOD.md steps 3 and 8). Prepended to stages that declare `masks`.

fn mask_fetch(base: u32, mask_row_words: u32, y: u32, q: i32) -> u32 {
    if (q < 0 || u32(q) >= mask_row_words) {
        return 0u;
    }
    return masks[base + y * mask_row_words + u32(q)];
}

// A bit-sliced counter: bit plane j of 32 per-pixel counts (named fields, not an array, so
// llvmpipe keeps it in registers).
struct Counter {
    b0: u32,
    b1: u32,
    b2: u32,
    b3: u32,
    b4: u32,
    b5: u32,
    b6: u32,
    b7: u32,
}

// Adds one to the count of every pixel whose bit is set in x (counts up to 255).
fn count_add(c: Counter, x: u32) -> Counter {
    var r = c;
    var carry = x;
    var next = r.b0 & carry;
    r.b0 ^= carry;
    carry = next;
    next = r.b1 & carry;
    r.b1 ^= carry;
    carry = next;
    next = r.b2 & carry;
    r.b2 ^= carry;
    carry = next;
    next = r.b3 & carry;
    r.b3 ^= carry;
    carry = next;
    next = r.b4 & carry;
    r.b4 ^= carry;
    carry = next;
    next = r.b5 & carry;
    r.b5 ^= carry;
    carry = next;
    next = r.b6 & carry;
    r.b6 ^= carry;
    r.b7 ^= next;
    return r;
}

// Bit-sliced `count >= need` for every pixel, from the most significant bit down.
fn count_at_least(c: Counter, need: u32) -> u32 {
    var ge = 0u;
    var eq = 0xffffffffu;
    let planes = array<u32, 8>(c.b7, c.b6, c.b5, c.b4, c.b3, c.b2, c.b1, c.b0);
    for (var j = 0u; j < 8u; j++) {
        let plane = planes[j];
        if (((need >> (7u - j)) & 1u) == 1u) {
            eq &= plane;
        } else {
            ge |= eq & plane;
            eq &= ~plane;
        }
    }
    return ge | eq;
}

// Row y (clamped) of a mask around word wx: words wx − 1, wx, wx + 1 (0 outside the row),
// and the row's first and last pixels, for replicated borders.
struct MaskRow {
    l: u32,
    c: u32,
    r: u32,
    first: u32,
    last: u32,
}

fn mask_row(base: u32, w: u32, h: u32, mask_row_words: u32, wx: u32, y: i32) -> MaskRow {
    let yc = u32(clamp(y, 0, i32(h) - 1));
    let l = mask_fetch(base, mask_row_words, yc, i32(wx) - 1);
    let c = mask_fetch(base, mask_row_words, yc, i32(wx));
    let r = mask_fetch(base, mask_row_words, yc, i32(wx) + 1);
    // The last pixel matters only where it lies in c or r (see mask_row_shifted).
    let last_bit = (w - 1u) & 31u;
    let last = select(r >> last_bit, c >> last_bit, wx + 1u >= mask_row_words) & 1u;
    return MaskRow(l, c, r, c & 1u, last);
}

// Bit i = the row's pixel clamp(32·wx + i + dx), for |dx| < 32, from its three words.
fn mask_row_shifted(m: MaskRow, w: u32, wx: u32, dx: i32) -> u32 {
    var word = m.c;
    if (dx > 0) {
        word = (m.c >> u32(dx)) | (m.r << u32(32 - dx));
    } else if (dx < 0) {
        word = (m.c << u32(-dx)) | (m.l >> u32(32 + dx));
    }
    let x0 = i32(wx * 32u) + dx;
    if (x0 < 0) {
        let low = (1u << u32(-x0)) - 1u;
        word = (word & ~low) | select(0u, low, m.first == 1u);
    }
    let first_out = i32(w) - x0;
    if (first_out < 32) {
        var high = 0xffffffffu;
        if (first_out > 0) {
            high = ~((1u << u32(first_out)) - 1u);
        }
        word = (word & ~high) | select(0u, high, m.last == 1u);
    }
    return word;
}

// Binary median of an odd size×size window (set when at least (size²+1)/2 are set), 32
// pixels at once: the bit-sliced counter adds the shifted rows, then a bit-sliced compare.
fn binary_median_word(base: u32, w: u32, h: u32, mask_row_words: u32, wx: u32, y: u32, size: u32) -> u32 {
    var cnt = Counter(0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u);
    let half = i32(size / 2u);
    for (var dy = -half; dy <= half; dy++) {
        let row = mask_row(base, w, h, mask_row_words, wx, i32(y) + dy);
        for (var dx = -half; dx <= half; dx++) {
            cnt = count_add(cnt, mask_row_shifted(row, w, wx, dx));
        }
    }
    return count_at_least(cnt, (size * size + 1u) / 2u) & valid_bits(wx, w);
}
