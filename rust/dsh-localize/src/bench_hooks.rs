//! What dsh-bench's localization benchmark needs of the filter's insides, and nothing else: it
//! hands a baseline the same likelihood field, cone table, walls and motion sampler as the
//! update it times. Not API (they change whenever the update does), hence `#[doc(hidden)]`.

pub use crate::cone::RAYS as CONE_RAYS;
pub use crate::field::{GridFrame, walls};
pub use crate::motion::Sampler;
