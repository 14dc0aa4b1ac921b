//! Names for the chains N = 1…5, with their configuration dimension D = N + 3 filled in.

use super::model::NTrailerModel;

/// One trailer (D = 4): the single-trailer robot of the paper.
pub type Chain1<T> = NTrailerModel<T, 1, 4>;
/// Two trailers (D = 5).
pub type Chain2<T> = NTrailerModel<T, 2, 5>;
/// Three trailers (D = 6).
pub type Chain3<T> = NTrailerModel<T, 3, 6>;
/// Four trailers (D = 7).
pub type Chain4<T> = NTrailerModel<T, 4, 7>;
/// Five trailers (D = 8).
pub type Chain5<T> = NTrailerModel<T, 5, 8>;
