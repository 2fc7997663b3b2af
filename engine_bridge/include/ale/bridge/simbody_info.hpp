#pragma once
// Link check for the Simbody engine bridge -- NOT a feature.
// Deliberately free of Simbody headers so that any translation unit may call it.
#include <string>

namespace ale::bridge {

/// Link/run smoke check: builds a tiny SimTK::MultibodySystem (ground + one
/// pendulum body on a Pin mobilizer), realizes it to Stage::Acceleration and
/// returns "Simbody <version>; mobilities=<nu>" (nu is 1 when all is well).
std::string SimbodyVersionString();

/// Number of mobilities of the same tiny system (expected: 1).
int SimbodySmokeMobilityCount();

}  // namespace ale::bridge
