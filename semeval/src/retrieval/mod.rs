//! The online retrieval protocol, as a loop detector inside SLAM is used (OverlapNet,
//! OverlapTransformer, Contour Context, SGLC): each query scan searches every scan stored
//! at least [`RetrievalProtocol::min_frame_gap`] frames before it, and only its best
//! candidates count. [`RetrievalProtocol::retrieve`] runs a detector over a sequence,
//! [`RetrievalEvaluation`] measures the result (max F1 of the top candidates, recall at
//! precision 1, extended precision, recall@k) beside a random candidate's chance level,
//! and [`write_retrieved`] / [`read_retrieved`] keep the candidates in a CSV file.

mod evaluation;
mod file;
mod protocol;

pub use evaluation::{RetrievalChance, RetrievalEvaluation};
pub use file::{
    RETRIEVED_HEADER, read_retrieved, retrieved_from_csv, retrieved_to_csv, write_retrieved,
};
pub use protocol::{Candidate, RetrievalProtocol, Retrieved};
