# One BLAS for the whole process, chosen at run time. keel links BLAS and LAPACK by their generic
# names (libblas.so.3, liblapack.so.3; BLA_VENDOR Generic in the top CMakeLists.txt), so that
# Debian's alternatives pick the implementation: OpenBLAS when libopenblas0-pthread is installed,
# else ATLAS or the reference BLAS; LD_LIBRARY_PATH selects another one for a comparison
# (scripts/bench-blas.sh). Debian's Ceres was built against ATLAS and its exported target also
# names libf77blas.so and libatlas.so, which would pin ATLAS's BLAS into every program that links
# it. keel_generic_blas(TARGET) removes those two from an imported target's link interface; the
# generic libblas.so / liblapack.so it also names stay.
function(keel_generic_blas target)
  get_target_property(libs ${target} INTERFACE_LINK_LIBRARIES)
  if(libs)
    list(FILTER libs EXCLUDE REGEX "/lib(f77blas|atlas)\\.so$")
    set_target_properties(${target} PROPERTIES INTERFACE_LINK_LIBRARIES "${libs}")
  endif()
endfunction()
