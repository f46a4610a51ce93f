//! When each axle of a block test reaches each block, for the time history's marks: the
//! arrival times `block_warnings` (run.rs) checks against the run, from the same axle table.

use crate::document::{Kind, Scenario};

/// One axle reaching one block.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockPassage {
    /// `front`, `middle` or `rear`.
    pub axle: &'static str,
    /// 1 or 2.
    pub block: usize,
    /// s from rest.
    pub time_s: f64,
}

impl Scenario {
    /// Each axle's arrival at each block of a block test, in time order (none for another
    /// kind): the block's position plus the axle's distance behind the front axle, over the
    /// speed.
    pub fn block_passages(&self) -> Vec<BlockPassage> {
        if self.kind != Kind::BlockTest {
            return Vec::new();
        }
        let p = self.model_parameters();
        let mut out = Vec::new();
        for (b, block) in self.blocks.iter().enumerate() {
            let position = block.position.unwrap_or(0.0);
            for (axle, wheel) in crate::run::AXLES {
                let distance = position + p.axle_distance(wheel);
                if distance >= 0.0 {
                    out.push(BlockPassage {
                        axle,
                        block: b + 1,
                        time_s: distance / p.speed,
                    });
                }
            }
        }
        out.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        out
    }
}
