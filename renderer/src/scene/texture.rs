//! (being written)
#[derive(Default)]
pub struct TextureLimits;
pub fn decode_texture() {}
