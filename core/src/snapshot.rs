//! Frozen Q-functions as bytes: a documented, versioned, little-endian format.

use crate::tiles::MAX_COORDINATES;

/// The most state variables a snapshot can describe.
pub const MAX_INPUTS: usize = MAX_COORDINATES - 2;

/// How a snapshot's tile coder groups the state variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum TileLayout {
    /// All variables tiled together ([`crate::tiles::JointTiling`]); ints `[action]`.
    Joint = 0,
    /// Each variable tiled alone ([`crate::tiles::PerVariableTiling`]); ints
    /// `[action, variable]`.
    PerVariable = 1,
}

/// Everything needed to rebuild a trained linear Q-function's features, besides its
/// weights: the tile coder and the action count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QMeta {
    /// Number of actions, `1..=MAX_ACTIONS`.
    pub num_actions: u32,
    /// Tilings (per variable for [`TileLayout::PerVariable`]).
    pub num_tilings: u32,
    /// The tile layout.
    pub layout: TileLayout,
    /// log2 of the weight count; indices come from [`crate::tiles::HashedTiles`].
    pub hash_bits: u32,
    /// Number of state variables, `1..=MAX_INPUTS`.
    pub num_inputs: u32,
    /// Tile width of each variable, in the variable's own unit (only the first
    /// `num_inputs` are used): a state variable `x_i` enters the tile coder as
    /// `x_i / tile_widths[i]`.
    pub tile_widths: [f64; MAX_INPUTS],
}

impl QMeta {
    /// Active tiles per action: `num_tilings` for a joint layout, `num_tilings ·
    /// num_inputs` per variable.
    pub fn tiles_per_action(&self) -> usize {
        match self.layout {
            TileLayout::Joint => self.num_tilings as usize,
            TileLayout::PerVariable => self.num_tilings as usize * self.num_inputs as usize,
        }
    }

    /// Number of weights, `2^hash_bits`.
    pub fn num_weights(&self) -> usize {
        1usize << self.hash_bits
    }
}
