// The one main() of every test executable (Catch2 v2, header-only).
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
