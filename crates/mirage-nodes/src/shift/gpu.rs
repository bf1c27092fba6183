use mirage_gpu::{GpuContext, GpuNode};
use mirage_graph::{NodeError, Plan, Step};

pub fn create(step: &Step, _plan: &Plan, _gpu: &GpuContext) -> Result<Box<dyn GpuNode>, NodeError> {
    Err(NodeError::internal(&step.node, "GPU implementation pending"))
}
