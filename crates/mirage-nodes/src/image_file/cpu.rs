use mirage_core::RgbaImage;
use mirage_cpu::{CpuNode, CpuPass};
use mirage_graph::{NodeError, Plan, Step};

struct ImageFileCpu(RgbaImage);

pub fn create(step: &Step, plan: &Plan) -> Result<Box<dyn CpuNode>, NodeError> {
    Ok(Box::new(ImageFileCpu(super::decode(step, plan)?)))
}

impl CpuNode for ImageFileCpu {
    fn run(&mut self, pass: &mut CpuPass<'_>) -> Result<(), NodeError> {
        pass.outputs[0].write(0, self.0.pixels());
        Ok(())
    }
}
