//! Float tensors read where they lie in burn's CPU backend (Flex), for the inference path's own
//! kernels ([`crate::conv`], [`crate::pool`]). `Tensor::into_data` copies a tensor whose buffer
//! is shared (a module's weights, always; an activation a residual branch still holds) and then
//! copies it again to realign it: on the paper policy that was a tenth of a frame's samples,
//! all on the calling thread while rayon's pool waited (docs/performance.md, section 11). Here
//! the tensor's buffer is borrowed through burn's backend extension API instead.

use burn::backend::flex::FlexTensor;
use burn::backend::Flex;
use burn::tensor::{Bytes, DType, Device, Tensor, TensorData};
use std::sync::Arc;

/// The values of an f32 tensor on Flex, contiguous, in row-major order of its dimensions.
pub struct Host(FlexTensor);

impl Host {
    /// The tensor's buffer, shared rather than copied (copied only when its layout is not
    /// contiguous, a transposed or narrowed view); `None` for another dtype, another device or a
    /// tensor under autodiff.
    pub fn of<const D: usize>(x: &Tensor<D>) -> Option<Self> {
        let device = x.device();
        if x.dtype() != DType::F32 || device.is_autodiff() || device != Device::flex() {
            return None;
        }
        let t = x.clone().try_into_primitive::<Flex>().ok()?;
        let t = if t.as_slice::<f32>().is_some() {
            t
        } else {
            t.to_contiguous()
        };
        t.as_slice::<f32>().is_some().then_some(Self(t))
    }

    /// The values.
    pub fn values(&self) -> &[f32] {
        // `of` made sure the layout is contiguous and the dtype f32.
        self.0.as_slice::<f32>().unwrap_or(&[])
    }

    /// The buffer the values lie in and the element they start at: the same for every tensor
    /// that shares them (a module's weight read again), so what is derived from the values
    /// can be kept per buffer ([`crate::conv::weights`]).
    pub(crate) fn buffer(&self) -> (Arc<Bytes>, usize) {
        (self.0.data_arc(), self.0.layout().start_offset())
    }
}

/// A tensor on `device` that takes `values` as its buffer (no copy).
pub fn tensor<const D: usize>(values: Vec<f32>, shape: [usize; D], device: &Device) -> Tensor<D> {
    Tensor::from_data(TensorData::new(values, shape), device)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Distribution;

    #[test]
    fn reads_what_into_data_reads() {
        let device = Device::flex();
        let x = Tensor::<3>::random([2, 3, 5], Distribution::Normal(0.0, 1.0), &device);
        let want = x.clone().into_data().try_to_vec::<f32>().expect("f32");
        let host = Host::of(&x).expect("an f32 tensor on flex");
        assert_eq!(host.values(), &want[..]);
        // A transposed view: its values in the view's own order.
        let t = x.clone().swap_dims(1, 2);
        let want = t.clone().into_data().try_to_vec::<f32>().expect("f32");
        assert_eq!(Host::of(&t).expect("a view").values(), &want[..]);
        // A narrowed view.
        let n = x.slice([0..2, 1..3, 0..5]);
        let want = n.clone().into_data().try_to_vec::<f32>().expect("f32");
        assert_eq!(Host::of(&n).expect("a slice").values(), &want[..]);
    }

    #[test]
    fn refuses_what_it_cannot_borrow() {
        let training = Device::flex().autodiff();
        let x = Tensor::<2>::ones([2, 2], &training);
        assert!(Host::of(&x).is_none());
        let ints = Tensor::<2, burn::tensor::Int>::ones([2, 2], &Device::flex());
        assert!(Host::of(&ints.float().cast(DType::F64)).is_none());
    }

    #[test]
    fn made_tensors_hold_their_values() {
        let device = Device::flex();
        let t = tensor(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [2, 3], &device);
        assert_eq!(t.dims(), [2, 3]);
        let back = Host::of(&t).expect("f32 on flex");
        assert_eq!(back.values(), &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }
}
