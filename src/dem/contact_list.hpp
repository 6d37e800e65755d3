// ContactList: the DEM's grain-grain contacts as the analysis reads them (the rows of the
// neighbour list in place), without the rest of the solver's interface.
#pragma once

#include "src/core_base/types.hpp"

namespace hdz {
namespace dem {

/// Grain-grain contacts for the analysis: row i of the CSR half list holds slots
/// [offsets(i), offsets(i+1)); slot s pairs i with neighbors(s) and is a contact when
/// overlap(s) > 0; the normal is (x_i - x_j)/|x_i - x_j|.
struct ContactList {
  IntView<> offsets, neighbors;
  ScalarView<> overlap;
  int n_grains = 0;
};

}  // namespace dem
}  // namespace hdz
