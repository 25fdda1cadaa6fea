# One folder per component, mirroring the source tree; shared helpers in test/lib.
foreach(d common daemon libvs plant_sim render tracker system faults)
  add_subdirectory(${d})
endforeach()
