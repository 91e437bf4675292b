// The translation unit that builds the unit tests' precompiled header (test/CMakeLists.txt).
