// The k-th smallest of all blocks' values, exactly (the value numpy's quantile with
// method='inverted_cdf' returns for the fraction k/n): what the bed height of §5.2 needs at
// every gas step without gathering the particles.
#pragma once
#include <vector>

#include "core/grid_block.hpp"

namespace fluidbed {

// k in [1, n] counts over the values of every block (n their total); values is reordered.
// One block: a selection (std::nth_element). Several: bisection on the value, each round one
// global count of the values at or below the midpoint among those still in play, until the
// interval holds one double; collective. NaN when no block holds a value.
double kth_smallest(std::vector<double>& values, double k, const GridBlock& block);

}  // namespace fluidbed
