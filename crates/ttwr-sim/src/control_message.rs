//! The per-loop control message `ttwr.ControlLoop`: flat `double` fields that Foxglove's plot
//! panel can plot one by one, encoded as protobuf by hand (fixed 64-bit fields, no allocation
//! per message) with its schema built once as a `FileDescriptorSet`.

use prost::Message;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};

use crate::record::LoopRecord;

/// Protobuf message name (the MCAP schema name).
pub const SCHEMA_NAME: &str = "ttwr.ControlLoop";

/// Field names in field-number order (number = index + 1). Units: SI, angles in rad.
pub const FIELDS: [&str; 69] = [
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
    let field = FIELDS
        .iter()
        .enumerate()
        .map(|(i, name)| FieldDescriptorProto {
            name: Some((*name).to_owned()),
            number: Some(i as i32 + 1),
            label: Some(Label::Optional as i32),
            r#type: Some(Type::Double as i32),
            json_name: Some((*name).to_owned()),
            ..Default::default()
        })
        .collect();
    let file = FileDescriptorProto {
        name: Some("ttwr/control_loop.proto".into()),
        package: Some("ttwr".into()),
        message_type: vec![DescriptorProto { name: Some("ControlLoop".into()), field, ..Default::default() }],
        syntax: Some("proto3".into()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}

/// The field values of one loop, in [`FIELDS`] order.
pub fn values(r: &LoopRecord<'_>) -> [f64; FIELDS.len()] {
    let o = r.out;
    let k = &o.kinematic;
    let rf = &o.reference;
    let p = r.plant_params;
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    [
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
    ]
}

/// Writes the protobuf encoding of `values` to `buf` (cleared first): for each non-zero field a
/// tag (varint of number·8 + 1, wire type 64-bit) and the little-endian double. Zeros are left
/// out, as proto3 does: every reader decodes an absent double as 0 (a quarter of the fields of an
/// FLDC run are zero: γ̂, γ̂̇, the robust torque, the disturbance, d0, the saturation flags).
pub fn encode(values: &[f64; FIELDS.len()], buf: &mut Vec<u8>) {
    buf.clear();
    for (i, v) in values.iter().enumerate() {
        // `-0.0 == 0.0`: a negative zero also reads back as +0, which no plot can tell apart.
        if *v == 0.0 {
            continue;
        }
        let tag = ((i as u32 + 1) << 3) | 1;
        if tag < 0x80 {
            buf.push(tag as u8);
        } else {
            buf.push((tag as u8 & 0x7f) | 0x80);
            buf.push((tag >> 7) as u8);
        }
        buf.extend_from_slice(&v.to_le_bytes());
    }
}

/// Decodes a message written by [`encode`] (or any protobuf encoder of the same schema): fields
/// absent from the message read as 0, as proto3 specifies.
///
/// # Errors
/// A description of the first malformed byte.
pub fn decode(bytes: &[u8]) -> Result<[f64; FIELDS.len()], String> {
    let mut out = [0.0; FIELDS.len()];
    let mut i = 0;
    while i < bytes.len() {
        let mut tag: u64 = 0;
        let mut shift = 0;
        loop {
            let Some(&b) = bytes.get(i) else { return Err("truncated tag".into()) };
            i += 1;
            tag |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                break;
            }
            shift += 7;
            if shift > 63 {
                return Err("tag varint too long".into());
            }
        }
        let (number, wire) = ((tag >> 3) as usize, tag & 7);
        if wire != 1 || number == 0 || number > FIELDS.len() {
            return Err(format!("unexpected field {number} with wire type {wire}"));
        }
        let Some(chunk) = bytes.get(i..i + 8) else { return Err("truncated double".into()) };
        let mut le = [0u8; 8];
        le.copy_from_slice(chunk);
        out[number - 1] = f64::from_le_bytes(le);
        i += 8;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_descriptor() {
        let mut v = [0.0; FIELDS.len()];
        for (i, x) in v.iter_mut().enumerate() {
            *x = i as f64 * 1.5 - 7.25;
        }
        let mut buf = Vec::new();
        encode(&v, &mut buf);
        assert_eq!(buf.len(), 15 * 9 + (FIELDS.len() - 15) * 10);
        assert_eq!(decode(&buf).unwrap(), v);
        v[3] = 0.0;
        v[40] = 0.0;
        encode(&v, &mut buf);
        assert_eq!(buf.len(), 14 * 9 + (FIELDS.len() - 16) * 10, "zeros are left out");
        assert_eq!(decode(&buf).unwrap(), v);
        assert!(decode(&buf[..buf.len() - 1]).is_err());
        let set = FileDescriptorSet::decode(descriptor_set().as_slice()).unwrap();
        assert_eq!(set.file[0].message_type[0].field.len(), FIELDS.len());
        let mut names = FIELDS.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), FIELDS.len(), "field names must be unique");
    }
}
