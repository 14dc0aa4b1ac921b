//! The per-loop control message `ttwr.ControlLoop`: a flat message
//! ([`crate::log::flat_message`]) of 69 `double` fields that Foxglove's plot panel can plot one
//! by one, on [`CONTROL_TOPIC`].

use crate::log::flat_message::{self, FlatMessage, encoder_room};
use crate::record::LoopRecord;

/// The control loop's topic.
pub const CONTROL_TOPIC: &str = "/ttwr/control";

/// Protobuf message name (the MCAP schema name).
pub const SCHEMA_NAME: &str = "ttwr.ControlLoop";

/// The control message: its topic, schema and fields.
pub const CONTROL_MESSAGE: FlatMessage = FlatMessage {
    topic: CONTROL_TOPIC,
    package: "ttwr",
    message: "ControlLoop",
    schema_name: SCHEMA_NAME,
    proto_file: "ttwr/control_loop.proto",
    fields: &CONTROL_FIELDS,
};

/// The encoder of control messages.
pub type Encoder = flat_message::Encoder<{ CONTROL_FIELDS.len() }, { encoder_room(CONTROL_FIELDS.len()) }>;

/// Field names in field-number order (number = index + 1). Units: SI, angles in rad.
pub const CONTROL_FIELDS: [&str; 69] = [
    "t",
    "x",
    "y",
    "th1",
    "th0",
    "u1",
    "u2",
    "v0",
    "omega0", // state
    "xr",
    "yr",
    "th1r",
    "th0r",
    "u1r",
    "u2r",
    "omega1r",
    "du1r",
    "domega1r",
    "du2r", // reference
    "ex",
    "ey",
    "eth1",
    "eth0",
    "z1",
    "z2",
    "z3",
    "z4",
    "V1",
    "w1",
    "w2", // tracking error
    "u1c",
    "u2c",
    "du1c",
    "du2c",
    "eps1",
    "eps2", // command
    "tau_ff_r",
    "tau_ff_l",
    "tau_fb_r",
    "tau_fb_l",
    "tau_rob_r",
    "tau_rob_l", // torque terms
    "tau_cmd_r",
    "tau_cmd_l",
    "tau_r",
    "tau_l",
    "sat_r",
    "sat_l", // torques
    "rho",
    "gamma0",
    "gamma1",
    "gamma2",
    "gamma3", // adaptive bound
    "gamma_dot0",
    "gamma_dot1",
    "gamma_dot2",
    "gamma_dot3",
    "sdot_norm",
    "q_norm", // adaptation
    "dist_r",
    "dist_l", // disturbance torque
    "m0",
    "m1",
    "I0",
    "I1",
    "d0",
    "d1",
    "r",
    "b", // plant parameters in force
];

/// The serialized `FileDescriptorSet` of `ttwr.ControlLoop` (MCAP schema encoding `protobuf`).
pub fn descriptor_set() -> Vec<u8> {
    CONTROL_MESSAGE.descriptor_set()
}

/// The field values of one loop, in [`CONTROL_FIELDS`] order.
pub fn control_values(r: &LoopRecord<'_>) -> [f64; CONTROL_FIELDS.len()] {
    let mut v = [0.0; CONTROL_FIELDS.len()];
    write_values(r, &mut v);
    v
}

/// Writes the field values of one loop, in [`CONTROL_FIELDS`] order, into `out`: what the threaded log
/// calls to fill its queue's slot in place, without building the array elsewhere and copying it.
#[inline]
pub fn write_values(r: &LoopRecord<'_>, out: &mut [f64; CONTROL_FIELDS.len()]) {
    let o = r.out;
    let k = &o.kinematic;
    let rf = &o.reference;
    let p = r.plant_params;
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    *out = [
        r.t_s,
        r.q[0],
        r.q[1],
        r.q[2],
        r.q[3],
        r.u[0],
        r.u[1],
        r.nu[0],
        r.nu[1],
        rf.xr,
        rf.yr,
        rf.th1r,
        rf.th0r,
        rf.u1r,
        rf.u2r,
        rf.omega1r,
        rf.du1r,
        rf.domega1r,
        rf.du2r,
        k.e[0],
        k.e[1],
        k.e[2],
        k.e[3],
        k.z[0],
        k.z[1],
        k.z[2],
        k.z[3],
        k.v1,
        k.w[0],
        k.w[1],
        k.u_c[0],
        k.u_c[1],
        k.du_c[0],
        k.du_c[1],
        o.eps[0],
        o.eps[1],
        o.tau_feedforward[0],
        o.tau_feedforward[1],
        o.tau_feedback[0],
        o.tau_feedback[1],
        o.tau_robust[0],
        o.tau_robust[1],
        o.tau[0],
        o.tau[1],
        r.tau_applied[0],
        r.tau_applied[1],
        flag(r.saturated[0]),
        flag(r.saturated[1]),
        o.rho,
        r.gamma_hat[0],
        r.gamma_hat[1],
        r.gamma_hat[2],
        r.gamma_hat[3],
        o.gamma_dot[0],
        o.gamma_dot[1],
        o.gamma_dot[2],
        o.gamma_dot[3],
        o.s_dot_norm,
        o.regressor[1],
        r.disturbance_torque[0],
        r.disturbance_torque[1],
        p.m0_kg,
        p.m1_kg,
        p.i0_kgm2,
        p.i1_kgm2,
        p.d0_m,
        p.d1_m,
        p.r_m,
        p.b_m,
    ];
}

/// Decodes a message written by the log's encoder (or any protobuf encoder of the same schema):
/// fields absent from the message read as 0, as proto3 specifies.
///
/// # Errors
/// A description of the first malformed byte.
pub fn decode_control_message(bytes: &[u8]) -> Result<[f64; CONTROL_FIELDS.len()], String> {
    let mut out = [0.0; CONTROL_FIELDS.len()];
    flat_message::decode_into(bytes, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use prost::Message;
    use prost_types::FileDescriptorSet;

    use super::*;
    use crate::log::flat_message::max_encoded_len;

    const MAX_ENCODED_LEN: usize = max_encoded_len(CONTROL_FIELDS.len());

    fn encode(values: &[f64; CONTROL_FIELDS.len()], buf: &mut Vec<u8>) {
        buf.clear();
        Encoder::default().encode_into(values, buf);
    }

    #[test]
    fn round_trip_and_descriptor() {
        let mut v = [0.0; CONTROL_FIELDS.len()];
        for (i, x) in v.iter_mut().enumerate() {
            *x = i as f64 * 1.5 - 7.25;
        }
        let mut buf = Vec::new();
        encode(&v, &mut buf);
        assert_eq!(buf.len(), 15 * 9 + (CONTROL_FIELDS.len() - 15) * 10);
        assert_eq!(decode_control_message(&buf).unwrap(), v);
        v[3] = 0.0;
        v[40] = 0.0;
        encode(&v, &mut buf);
        assert_eq!(buf.len(), 14 * 9 + (CONTROL_FIELDS.len() - 16) * 10, "zeros are left out");
        assert_eq!(decode_control_message(&buf).unwrap(), v);
        assert!(decode_control_message(&buf[..buf.len() - 1]).is_err());
        let set = FileDescriptorSet::decode(descriptor_set().as_slice()).unwrap();
        assert_eq!(set.file[0].message_type[0].field.len(), CONTROL_FIELDS.len());
        let mut names = CONTROL_FIELDS.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), CONTROL_FIELDS.len(), "field names must be unique");
    }

    /// Fields 1 (`t`), 2 (`x`), 15 (`u2r`, the last one-byte tag), 16 (`omega1r`, the first
    /// two-byte tag) and 69 (`b`) as prost reads them: an independent proto3 decoder, which
    /// skips the fields it does not know.
    #[derive(Clone, PartialEq, prost::Message)]
    struct Some5 {
        #[prost(double, tag = "1")]
        t: f64,
        #[prost(double, tag = "2")]
        x: f64,
        #[prost(double, tag = "15")]
        u2r: f64,
        #[prost(double, tag = "16")]
        omega1r: f64,
        #[prost(double, tag = "69")]
        b: f64,
    }

    /// +0.0 is left out and reads back as +0.0; −0.0, NaN (with its payload), ±∞ and the
    /// smallest subnormal are written and read back bit for bit, by [`decode`] and by prost.
    #[test]
    fn zeros_are_left_out_and_every_other_value_round_trips_bit_for_bit() {
        let nan = f64::from_bits(0x7ff8_0000_dead_beef);
        let specials = [-0.0, nan, f64::INFINITY, f64::NEG_INFINITY, f64::from_bits(1), 1.0];
        let mut buf = Vec::new();
        for (k, special) in specials.into_iter().enumerate() {
            // Every field +0.0 except a rotating subset holding the special value.
            let mut v = [0.0; CONTROL_FIELDS.len()];
            for (i, x) in v.iter_mut().enumerate() {
                if (i + k) % 3 == 0 || [0, 1, 14, 15, 68].contains(&i) {
                    *x = special;
                }
            }
            encode(&v, &mut buf);
            let present = v.iter().enumerate().filter(|(_, x)| x.to_bits() != 0);
            let len: usize = present.map(|(i, _)| if i < 15 { 9 } else { 10 }).sum();
            assert_eq!(buf.len(), len, "only the +0.0 fields are left out ({special})");
            let back = decode_control_message(&buf).unwrap();
            assert_eq!(back.map(f64::to_bits), v.map(f64::to_bits), "{special}");
            let p = Some5::decode(buf.as_slice()).unwrap();
            for (got, want) in [(p.t, v[0]), (p.x, v[1]), (p.u2r, v[14]), (p.omega1r, v[15]), (p.b, v[68])] {
                assert_eq!(got.to_bits(), want.to_bits(), "prost reads {special} back");
            }
        }
        encode(&[0.0; CONTROL_FIELDS.len()], &mut buf);
        assert!(buf.is_empty(), "an all-zero message is empty");
        assert_eq!(decode_control_message(&buf).unwrap().map(f64::to_bits), [0; CONTROL_FIELDS.len()]);
        assert_eq!(Some5::decode(buf.as_slice()).unwrap(), Some5::default(), "absent reads as 0.0");
    }

    /// The encoding is the one prost writes for the same values (proto3: a field at +0.0 left
    /// out), field for field, for a message with every field present.
    #[test]
    fn a_full_message_is_what_a_protobuf_encoder_writes() {
        let v: [f64; CONTROL_FIELDS.len()] = std::array::from_fn(|i| (i as f64 - 30.5) * 0.37);
        let mut buf = Vec::new();
        encode(&v, &mut buf);
        assert_eq!(buf.len(), MAX_ENCODED_LEN);
        let p = Some5 { t: v[0], x: v[1], u2r: v[14], omega1r: v[15], b: v[68] };
        let ours = Some5::decode(buf.as_slice()).unwrap();
        assert_eq!(ours, p);
        // prost's own bytes for the five fields are ours with the other 64 fields left out.
        let five = std::array::from_fn(|i| if [0, 1, 14, 15, 68].contains(&i) { v[i] } else { 0.0 });
        encode(&five, &mut buf);
        assert_eq!(buf, p.encode_to_vec());
    }
}
