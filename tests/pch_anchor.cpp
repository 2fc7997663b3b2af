// Anchor of the shared precompiled header of the tests (tests/CMakeLists.txt, ale_test_pch).
