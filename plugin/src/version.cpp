#include "ale/version.hpp"

#include <Eigen/Core>

#ifndef ALE_VERSION_STRING
#define ALE_VERSION_STRING "0.0.0"
#endif

namespace ale {

const char* Version() { return ALE_VERSION_STRING; }

int EigenMaxAlignBytesInPlugin() { return EIGEN_MAX_ALIGN_BYTES; }
int EigenMaxStaticAlignBytesInPlugin() { return EIGEN_MAX_STATIC_ALIGN_BYTES; }

}  // namespace ale
