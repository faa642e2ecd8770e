# keel_models: built-in plants and controllers (UH-60 pitch hold, later the quadrotor).
file(GLOB KEEL_MODELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(keel_models ${KEEL_MODELS_SOURCES})
target_link_libraries(keel_models PUBLIC keel_synthesis PRIVATE keel_warnings)
keel_unity_build(keel_models 12)
