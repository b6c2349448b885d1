//! (being written)
pub fn build_mip_chain() {}
