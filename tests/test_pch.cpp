// Empty translation unit of sprung_test_pch (tests/CMakeLists.txt): the target
// only builds the precompiled header that the test executables reuse.
