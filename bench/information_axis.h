// The information kernels that the vectorisation-axis measurement retired (docs/results/kernels.md,
// "Vectorisation axis"): kept beside the benchmark that compares them with the product's kernel
// (kernels::SimdKernels::information, lanes = features, compacted), for the best target this
// CPU supports. Same contract as kernels::InformationFn.
#pragma once

#include "paplan/kernels/perception_simd.h"

namespace paplan::bench {

// Lanes = features in one pass, the invisible lanes masked out.
kernels::InformationFn MaskedInformationKernel();
// Lanes = poses (the samples of all candidates, flattened), the features broadcast.
kernels::InformationFn AcrossPosesInformationKernel();

}  // namespace paplan::bench
