// Private entry points of the fixed-length elastic kernels (element_elastic.cpp, quadrature path;
// invariant_elastic.cpp, invariant path) with an explicit register-tile shape.
//
// The public SolidElement / InvariantElastic calls use KernelShape::kNative: the lane count and
// register count of the build's ISA (simd.hpp). KernelShape::kAvx512 instantiates the same kernels
// with the tiles of an AVX-512 build (8 lanes, 32 registers), on narrower ISAs through the struct
// form simd::Packed<8>: slow there (the tiles spill), but the same tile logic, so that a test on an
// AVX2 machine checks what an AVX-512 build runs (tests/test_element_fixed.cpp).
#pragma once

#include "ale/element.hpp"
#include "ale/invariant_elastic.hpp"

namespace ale {
namespace detail {

enum class KernelShape { kNative, kAvx512 };

struct KernelAccess {
  // As SolidElement::CalcElasticForce / CalcElasticForceAndTangent (either path).
  static void ElasticForce(const SolidElement& el, const FixedLengthTables& t, const Mat3x32& e,
                           const Mat3x32* e_dot, Vec96* f, KernelShape shape, double* energy = nullptr);
  static void ElasticForceAndTangent(const SolidElement& el, const FixedLengthTables& t, const Mat3x32& e,
                                     const Mat3x32* e_dot, Vec96* f, Mat96* K, Mat96* R, const Mat3x32* de,
                                     KernelShape shape);
  // As InvariantElastic::CalcForce / CalcForceAndTangent.
  static void InvariantForce(const InvariantElastic& inv, const Mat3x32& e, const Mat3x32* e_dot, double beta,
                             Vec96* f, KernelShape shape, double* energy = nullptr);
  static void InvariantForceAndTangent(const InvariantElastic& inv, const Mat3x32& e, const Mat3x32* e_dot,
                                       double beta, Vec96* f, Mat96* K, Mat96* R, const Mat3x32* de,
                                       KernelShape shape);
};

}  // namespace detail
}  // namespace ale
