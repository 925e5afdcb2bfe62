//! 2-D Morton codes for tile-local coordinates below 256 (x in even bits, y in odd bits).

#[inline(always)]
fn spread(v: u32) -> u32 {
    let mut v = v & 0xFF;
    v = (v | (v << 4)) & 0x0F0F;
    v = (v | (v << 2)) & 0x3333;
    (v | (v << 1)) & 0x5555
}

#[inline(always)]
fn compact(m: u32) -> u32 {
    let mut m = m & 0x5555;
    m = (m | (m >> 1)) & 0x3333;
    m = (m | (m >> 2)) & 0x0F0F;
    (m | (m >> 4)) & 0x00FF
}

/// Morton index of local pixel `(x, y)`, both `< 256`.
#[inline]
pub fn morton_encode(x: u32, y: u32) -> u32 {
    spread(x) | (spread(y) << 1)
}

/// Local pixel `(x, y)` of Morton index `m`.
#[inline]
pub fn morton_decode(m: u32) -> (u32, u32) {
    (compact(m), compact(m >> 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_is_a_bijection() {
        for edge in [8u32, 16] {
            let mut seen = [false; 256];
            for y in 0..edge {
                for x in 0..edge {
                    let m = morton_encode(x, y);
                    assert!(m < edge * edge);
                    assert!(!seen[m as usize]);
                    seen[m as usize] = true;
                    assert_eq!(morton_decode(m), (x, y));
                    if x % 2 == 0 {
                        assert_eq!(morton_encode(x + 1, y) - m, 1);
                    }
                }
            }
        }
        assert_eq!(morton_encode(1, 0), 1);
        assert_eq!(morton_encode(0, 1), 2);
        assert_eq!(morton_encode(3, 3), 15);
    }
}
