//! The chain's state message `ttwr.ChainLoop` on [`CHAIN_TOPIC`]: a flat message
//! ([`crate::log::FlatMessage`]) written with the control loop's encoder, so that Foxglove plots
//! `/ttwr/chain.lateral_error`, `/ttwr/chain.psi2`, … and the log reader reads its columns back
//! (`read_control_log_with(path, &ReadOptions::of(CHAIN_MESSAGE))`).

use ttwr_core::ntrailer::MAX_TRAILERS;

use crate::log::FlatMessage;
use crate::log::flat_message::{self, encoder_room};
use crate::ntrailer::run::ChainRecord;

/// Topic of the chain's state.
pub const CHAIN_TOPIC: &str = "/ttwr/chain";

/// The fields of a chain message, in field-number order: the time, the number of trailers N,
/// the last trailer's lateral error in its reference frame, the tractor's error (e_x, e_y,
/// e_θ0), ν = (v0, ω0), the commanded ν_c = (v_c, ω_c), the torque applied (after saturation)
/// and the hitch angles ψ_i = θ_{i−1} − θ_i, trailer 1 first (those past N are 0). SI units,
/// angles in rad.
pub const CHAIN_FIELDS: [&str; 12 + MAX_TRAILERS] = [
    "t",
    "trailers",
    "lateral_error",
    "ex",
    "ey",
    "eth0",
    "v0",
    "omega0",
    "v_c",
    "omega_c",
    "tau_r",
    "tau_l",
    "psi1",
    "psi2",
    "psi3",
    "psi4",
    "psi5",
];

/// The chain message: its topic, schema and fields.
pub const CHAIN_MESSAGE: FlatMessage = FlatMessage {
    topic: CHAIN_TOPIC,
    package: "ttwr",
    message: "ChainLoop",
    schema_name: "ttwr.ChainLoop",
    proto_file: "ttwr/chain_loop.proto",
    fields: &CHAIN_FIELDS,
};

/// The encoder of chain messages.
pub type ChainEncoder = flat_message::Encoder<{ CHAIN_FIELDS.len() }, { encoder_room(CHAIN_FIELDS.len()) }>;

/// The field values of one record, in [`CHAIN_FIELDS`] order.
pub fn chain_values(r: &ChainRecord) -> [f64; CHAIN_FIELDS.len()] {
    let [ex, ey, eth0] = r.tractor_error;
    let [psi1, psi2, psi3, psi4, psi5] = r.hitch_rad;
    [
        r.t_s,
        (r.bodies - 1) as f64,
        r.lateral_error_m,
        ex,
        ey,
        eth0,
        r.nu[0],
        r.nu[1],
        r.nu_c[0],
        r.nu_c[1],
        r.tau[0],
        r.tau[1],
        psi1,
        psi2,
        psi3,
        psi4,
        psi5,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::decode_into;

    /// Every field of a record comes back from its encoding at its name, bit for bit; the
    /// field names are unique and the descriptor holds them all.
    #[test]
    fn a_record_reads_back_by_field_name() {
        let r = ChainRecord {
            step: 7,
            t_s: 0.007,
            bodies: 4,
            poses: [[0.0; 3]; MAX_TRAILERS + 1],
            reference_poses: [[0.0; 3]; MAX_TRAILERS + 1],
            hitch_rad: [0.1, -0.2, 0.3, 0.0, 0.0],
            lateral_error_m: -1.5e-3,
            tractor_error: [1e-3, -2e-3, 0.05],
            nu: [0.1, -0.4],
            nu_c: [0.11, -0.39],
            tau: [0.25, -0.5],
        };
        let mut buf = Vec::new();
        ChainEncoder::default().encode_into(&chain_values(&r), &mut buf);
        let mut back = [f64::NAN; CHAIN_FIELDS.len()];
        decode_into(&buf, &mut back).unwrap_or_else(|e| panic!("{e}"));
        let at = |name: &str| back[CHAIN_MESSAGE.field_index(name).unwrap_or(usize::MAX)];
        assert_eq!(
            [at("t"), at("trailers"), at("lateral_error"), at("ex"), at("ey"), at("eth0")],
            [0.007, 3.0, -1.5e-3, 1e-3, -2e-3, 0.05]
        );
        assert_eq!([at("v0"), at("omega0"), at("v_c"), at("omega_c")], [0.1, -0.4, 0.11, -0.39]);
        assert_eq!(
            [at("tau_r"), at("tau_l"), at("psi1"), at("psi2"), at("psi3")],
            [0.25, -0.5, 0.1, -0.2, 0.3]
        );
        let mut names = CHAIN_FIELDS.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), CHAIN_FIELDS.len(), "field names must be unique");
        let set = <prost_types::FileDescriptorSet as prost::Message>::decode(
            CHAIN_MESSAGE.descriptor_set().as_slice(),
        )
        .unwrap_or_default();
        assert_eq!(set.file[0].message_type[0].field.len(), CHAIN_FIELDS.len());
        assert_eq!(set.file[0].message_type[0].name.as_deref(), Some("ChainLoop"));
    }
}
