//! The protobuf encoder of a flat message (every field a `double`, [`super::FlatMessage`]): a
//! tag and a little-endian double for each field that is not +0.0, in field-number order, with
//! the layout of the last message kept, because a run's messages leave out the same fields
//! message after message.

/// Fields 1–15 have a one-byte tag (a varint of number·8 + 1 < 128), the others two.
const SHORT_TAGS: usize = 15;

/// The longest encoding of a message of `fields` fields: every field present.
pub const fn max_encoded_len(fields: usize) -> usize {
    if fields <= SHORT_TAGS { fields * 9 } else { SHORT_TAGS * 9 + (fields - SHORT_TAGS) * 10 }
}

/// The room an [`Encoder`] of `fields` fields builds a message in: the longest message and a
/// scratch of 8 bytes past it, where a left-out field's value is written (and then cut off), so
/// that every field is written, present or not, without a branch.
pub const fn encoder_room(fields: usize) -> usize {
    max_encoded_len(fields) + 8
}

/// Encodes the messages of one schema of `N` fields (at most 2,047: two-byte tags), keeping the
/// layout of the last one: its tags in place and where each value goes (a field was present
/// exactly when its value does not go to the scratch). `ROOM` is [`encoder_room`]`(N)`, checked
/// at compile time (a const generic cannot be computed from another on stable Rust).
///
/// A message whose present fields are the last one's is encoded by copying the layout and
/// writing all `N` values at their places, independent stores with no data-dependent offset (a
/// left-out field's value goes to the scratch past the message's end); another one rebuilds the
/// layout first. The bytes are the same either way: proto3's encoding with +0.0 left out
/// ([`encode`]).
#[derive(Debug, Clone)]
pub struct Encoder<const N: usize, const ROOM: usize> {
    /// The last message's bytes with its tags in place, followed by the scratch.
    layout: [u8; ROOM],
    /// Its length, without the scratch.
    len: usize,
    /// Where field i's value goes in it: after its tag if it was present (not +0.0), else
    /// [`Self::SCRATCH`].
    value_at: [usize; N],
}

impl<const N: usize, const ROOM: usize> Default for Encoder<N, ROOM> {
    /// The layout of a message with every field +0.0: empty.
    fn default() -> Self {
        const { assert!(ROOM == encoder_room(N) && N < 2048, "ROOM must be encoder_room(N)") };
        Self { layout: [0; ROOM], len: 0, value_at: [Self::SCRATCH; N] }
    }
}

impl<const N: usize, const ROOM: usize> Encoder<N, ROOM> {
    /// Where a left-out field's value is written: past the longest message.
    const SCRATCH: usize = max_encoded_len(N);

    /// Each field's tag (varint of number·8 + 1, wire type 64-bit) and its length in bytes:
    /// built at compile time, so that the encoder does no varint arithmetic.
    const TAGS: [([u8; 2], usize); N] = {
        let mut tags = [([0u8; 2], 0); N];
        let mut i = 0;
        while i < N {
            let tag = ((i as u32 + 1) << 3) | 1;
            tags[i] = if tag < 0x80 {
                ([tag as u8, 0], 1)
            } else {
                ([(tag as u8 & 0x7f) | 0x80, (tag >> 7) as u8], 2)
            };
            i += 1;
        }
        tags
    };

    /// Appends the protobuf encoding of `values` to `out`, as [`encode`] writes it: what the
    /// log writer calls to encode a message straight into its open chunk.
    pub fn encode_into(&mut self, values: &[f64; N], out: &mut Vec<u8>) {
        // The writer thread's hot loop: a run's messages nearly always leave out the fields the
        // last one did (a controller's unused terms stay +0.0), so the layout is checked while
        // the values are written into it, and rebuilt only when it does not fit.
        let start = out.len();
        out.extend_from_slice(&self.layout);
        if !self.fill(values, out) {
            self.relayout(values);
            out.truncate(start);
            out.extend_from_slice(&self.layout);
            let fits = self.fill(values, out);
            debug_assert!(fits, "a layout made from the values fits them");
        }
        out.truncate(start + self.len);
    }

    /// Writes every value at its place in the room at the end of `out` and tells whether the
    /// layout fits: each field present exactly when it is not +0.0.
    fn fill(&self, values: &[f64; N], out: &mut [u8]) -> bool {
        let at_room = out.len() - ROOM;
        let Some(room) = out.get_mut(at_room..).and_then(|r| <&mut [u8; ROOM]>::try_from(r).ok()) else {
            return false;
        };
        let mut misfit = false;
        for (v, &at) in values.iter().zip(&self.value_at) {
            // `at` is at most SCRATCH by construction; the clamp lets the compiler drop the
            // bounds check.
            let at = at.min(Self::SCRATCH);
            if let Some(slot) = room.get_mut(at..at + 8) {
                slot.copy_from_slice(&v.to_le_bytes());
            }
            misfit |= (v.to_bits() != 0) != (at != Self::SCRATCH);
        }
        !misfit
    }

    /// Makes the layout that of `values`: tags of the present fields in field order, the other
    /// fields' values sent to the scratch.
    fn relayout(&mut self, values: &[f64; N]) {
        let mut end = 0;
        for ((v, &(tag, tag_len)), value_at) in values.iter().zip(&Self::TAGS).zip(&mut self.value_at) {
            *value_at = Self::SCRATCH;
            if v.to_bits() != 0 {
                if let (Some(slot), Some(tag)) = (self.layout.get_mut(end..end + tag_len), tag.get(..tag_len))
                {
                    slot.copy_from_slice(tag);
                }
                *value_at = end + tag_len;
                end += tag_len + 8;
            }
        }
        self.len = end;
    }
}

/// Writes the protobuf encoding of `values` to `buf` (cleared first): for each field that is
/// not +0.0 a tag (varint of number·8 + 1, wire type 64-bit) and the little-endian double.
/// +0.0 is left out, as proto3 does (every reader decodes an absent double as +0.0; a quarter
/// of the fields of an FLDC run are zero: γ̂, γ̂̇, the robust torque, the disturbance, d0, the
/// saturation flags); −0.0, NaN and ±∞ are written, so every value reads back bit for bit. The
/// tests' one-shot form of [`Encoder::encode_into`].
#[cfg(test)]
pub fn encode<const N: usize, const ROOM: usize>(values: &[f64; N], buf: &mut Vec<u8>) {
    buf.clear();
    Encoder::<N, ROOM>::default().encode_into(values, buf);
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The control message's size (`ttwr.ControlLoop`): short and two-byte tags both.
    const N: usize = 69;
    type Control = Encoder<N, { encoder_room(N) }>;

    /// proto3's encoding of the message as the specification words it, written out plainly (a
    /// varint tag, then the double, for each field not +0.0): an oracle that shares nothing with
    /// the encoder.
    fn plain<const M: usize>(values: &[f64; M]) -> Vec<u8> {
        let mut out = Vec::new();
        for (number, v) in (1u64..).zip(values) {
            if v.to_bits() == 0 {
                continue;
            }
            let mut tag = (number << 3) | 1;
            while tag >= 0x80 {
                out.push((tag as u8 & 0x7f) | 0x80);
                tag >>= 7;
            }
            out.push(tag as u8);
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// The values of a message: a field is +0.0 where `zero` says so, else −0.0 (one in five)
    /// or a bit pattern drawn from `seed` (any exponent and mantissa, NaNs among them), never
    /// +0.0.
    fn message<const M: usize>(seed: u64, zero: &[bool]) -> [f64; M] {
        let mut state = seed | 1;
        std::array::from_fn(|i| {
            // xorshift64*
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            let bits = state.wrapping_mul(0x2545_f491_4f6c_dd1d);
            match (zero.get(i).copied().unwrap_or(false), bits % 5) {
                (true, _) => 0.0,
                (false, 0) => -0.0,
                (false, _) => f64::from_bits(bits.max(1)),
            }
        })
    }

    proptest! {
        /// One encoder, reused over a run of messages whose +0.0 fields stay the same for a while
        /// and then change (a saturation flag set, a torque term leaving zero), appends to one
        /// buffer exactly the concatenation of each message's plain proto3 encoding.
        #[test]
        fn a_reused_encoder_writes_what_proto3_specifies(
            mut zero in prop::collection::vec(any::<bool>(), N),
            steps in prop::collection::vec((any::<u64>(), prop::collection::vec(0..N, 0..3)), 1..24),
        ) {
            let mut encoder = Control::default();
            let (mut got, mut want) = (Vec::new(), Vec::new());
            for (seed, flips) in steps {
                for f in flips {
                    if let Some(z) = zero.get_mut(f) {
                        *z = !*z;
                    }
                }
                let v: [f64; N] = message(seed, &zero);
                encoder.encode_into(&v, &mut got);
                want.extend_from_slice(&plain(&v));
                prop_assert_eq!(&got, &want);
            }
        }
    }

    /// A field that turns +0.0 drops out of the next message and comes back when it leaves zero,
    /// the rest of the message unchanged: each of the four messages is its plain encoding.
    #[test]
    fn a_field_leaving_and_reaching_zero_changes_the_layout_both_ways() {
        let mut encoder = Control::default();
        let full: [f64; N] = message(7, &[]);
        let mut gap = full;
        gap[20] = 0.0;
        let mut buf = Vec::new();
        for v in [full, gap, gap, full, [0.0; N], full] {
            buf.clear();
            encoder.encode_into(&v, &mut buf);
            assert_eq!(buf, plain(&v));
        }
        assert_eq!(plain(&gap).len() + 10, max_encoded_len(N), "field 21 has a two-byte tag");
    }

    /// Messages of other sizes (the chain's 17 fields, a 4-field one with short tags only, one
    /// of 1) encode as proto3 specifies too, and an all-zero one is empty.
    #[test]
    fn every_message_size_encodes_as_proto3_specifies() {
        fn check<const M: usize, const ROOM: usize>() {
            let mut encoder = Encoder::<M, ROOM>::default();
            for (seed, zero) in [(3, vec![]), (11, vec![true, false, true]), (5, vec![true; M])] {
                let v: [f64; M] = message(seed, &zero);
                let mut buf = Vec::new();
                encoder.encode_into(&v, &mut buf);
                assert_eq!(buf, plain(&v), "{M} fields");
                let mut one_shot = Vec::new();
                encode::<M, ROOM>(&v, &mut one_shot);
                assert_eq!(one_shot, buf);
            }
            assert_eq!(plain(&[1.0; M]).len(), max_encoded_len(M));
        }
        check::<17, { encoder_room(17) }>();
        check::<4, { encoder_room(4) }>();
        check::<1, { encoder_room(1) }>();
    }
}
