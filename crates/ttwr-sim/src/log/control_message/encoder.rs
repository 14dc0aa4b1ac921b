//! The protobuf encoder of `ttwr.ControlLoop`: a tag and a little-endian double for each field
//! that is not +0.0, in field-number order, with the layout of the last message kept, because
//! a run's messages leave out the same fields loop after loop.

use super::CONTROL_FIELDS;

/// Fields 1–15 have a one-byte tag (a varint of number·8 + 1 < 128), the others two.
const SHORT_TAGS: usize = 15;

/// The longest encoding of a message: every field present.
pub const MAX_ENCODED_LEN: usize = SHORT_TAGS * 9 + (CONTROL_FIELDS.len() - SHORT_TAGS) * 10;

/// Where a left-out field's value is written (and then cut off): 8 bytes past the longest
/// message, so that every field is written, present or not, without a branch.
const SCRATCH: usize = MAX_ENCODED_LEN;

/// The room a message is built in: the longest message and the scratch.
const ROOM: usize = SCRATCH + 8;

/// Each field's tag (varint of number·8 + 1, wire type 64-bit) and its length in bytes: built at
/// compile time, so that the encoder does no varint arithmetic.
const TAGS: [([u8; 2], usize); CONTROL_FIELDS.len()] = {
    let mut tags = [([0u8; 2], 0); CONTROL_FIELDS.len()];
    let mut i = 0;
    while i < CONTROL_FIELDS.len() {
        let tag = ((i as u32 + 1) << 3) | 1;
        tags[i] =
            if tag < 0x80 { ([tag as u8, 0], 1) } else { ([(tag as u8 & 0x7f) | 0x80, (tag >> 7) as u8], 2) };
        i += 1;
    }
    tags
};

/// Encodes control messages, keeping the layout of the last one: its tags in place and where
/// each value goes (a field was present exactly when its value does not go to the scratch).
///
/// A message whose present fields are the last one's is encoded by copying the layout and
/// writing all 69 values at their places, independent stores with no data-dependent offset (a
/// left-out field's value goes to a scratch past the message's end); another one rebuilds the
/// layout first. The bytes are the same either way: [`encode`]'s, proto3's encoding with +0.0
/// left out.
#[derive(Debug, Clone)]
pub struct Encoder {
    /// The last message's bytes with its tags in place, followed by the scratch.
    layout: [u8; ROOM],
    /// Its length, without the scratch.
    len: usize,
    /// Where field i's value goes in it: after its tag if it was present (not +0.0), else
    /// [`SCRATCH`].
    value_at: [usize; CONTROL_FIELDS.len()],
}

impl Default for Encoder {
    /// The layout of a message with every field +0.0: empty.
    fn default() -> Self {
        Self { layout: [0; ROOM], len: 0, value_at: [SCRATCH; CONTROL_FIELDS.len()] }
    }
}

impl Encoder {
    /// Appends the protobuf encoding of `values` to `out`, as [`encode`] writes it: what the
    /// log writer calls to encode a message straight into its open chunk.
    pub fn encode_into(&mut self, values: &[f64; CONTROL_FIELDS.len()], out: &mut Vec<u8>) {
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
    fn fill(&self, values: &[f64; CONTROL_FIELDS.len()], out: &mut [u8]) -> bool {
        let at_room = out.len() - ROOM;
        let Some(room) = out.get_mut(at_room..).and_then(|r| <&mut [u8; ROOM]>::try_from(r).ok()) else {
            return false;
        };
        let mut misfit = false;
        for (v, &at) in values.iter().zip(&self.value_at) {
            // `at` is at most SCRATCH by construction; the clamp lets the compiler drop the
            // bounds check.
            let at = at.min(SCRATCH);
            if let Some(slot) = room.get_mut(at..at + 8) {
                slot.copy_from_slice(&v.to_le_bytes());
            }
            misfit |= (v.to_bits() != 0) != (at != SCRATCH);
        }
        !misfit
    }

    /// Makes the layout that of `values`: tags of the present fields in field order, the other
    /// fields' values sent to the scratch.
    fn relayout(&mut self, values: &[f64; CONTROL_FIELDS.len()]) {
        let mut end = 0;
        for ((v, &(tag, tag_len)), value_at) in values.iter().zip(&TAGS).zip(&mut self.value_at) {
            *value_at = SCRATCH;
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
pub fn encode(values: &[f64; CONTROL_FIELDS.len()], buf: &mut Vec<u8>) {
    buf.clear();
    Encoder::default().encode_into(values, buf);
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// proto3's encoding of the message as the specification words it, written out plainly (a
    /// varint tag, then the double, for each field not +0.0): an oracle that shares nothing with
    /// the encoder.
    fn plain(values: &[f64; CONTROL_FIELDS.len()]) -> Vec<u8> {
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
    fn message(seed: u64, zero: &[bool]) -> [f64; CONTROL_FIELDS.len()] {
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
            mut zero in prop::collection::vec(any::<bool>(), CONTROL_FIELDS.len()),
            steps in prop::collection::vec((any::<u64>(), prop::collection::vec(0..CONTROL_FIELDS.len(), 0..3)), 1..24),
        ) {
            let mut encoder = Encoder::default();
            let (mut got, mut want) = (Vec::new(), Vec::new());
            for (seed, flips) in steps {
                for f in flips {
                    if let Some(z) = zero.get_mut(f) {
                        *z = !*z;
                    }
                }
                let v = message(seed, &zero);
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
        let mut encoder = Encoder::default();
        let full = message(7, &[]);
        let mut gap = full;
        gap[20] = 0.0;
        let mut buf = Vec::new();
        for v in [full, gap, gap, full, [0.0; CONTROL_FIELDS.len()], full] {
            buf.clear();
            encoder.encode_into(&v, &mut buf);
            assert_eq!(buf, plain(&v));
        }
        assert_eq!(plain(&gap).len() + 10, MAX_ENCODED_LEN, "field 21 has a two-byte tag");
    }
}
