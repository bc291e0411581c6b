# cmake -DNM=<nm> -DIMAGE=<elf> -P check_no_heap.cmake
# Fails (and deletes the image, so the next build relinks and checks again) when the linked
# image defines or references any allocator entry point.
execute_process(COMMAND ${NM} ${IMAGE} OUTPUT_VARIABLE symbols RESULT_VARIABLE nm_result)
if(NOT nm_result EQUAL 0)
  message(FATAL_ERROR "${NM} ${IMAGE} failed")
endif()
set(found)
string(REPLACE "\n" ";" lines "${symbols}")
foreach(line IN LISTS lines)
  # Plain and reentrant C allocators, sbrk, and every operator new / delete (_Znw, _Zna, _Zdl,
  # _Zda with any argument list).
  if(line MATCHES " ([A-Za-z]) (_?_?(malloc|free|calloc|realloc|memalign|_malloc_r|_free_r|_calloc_r|_realloc_r|_memalign_r|sbrk|_sbrk|_sbrk_r)|_Zn[wa][a-zA-Z0-9_]*|_Zd[la][a-zA-Z0-9_]*)$")
    list(APPEND found "${CMAKE_MATCH_2}")
  endif()
endforeach()
if(found)
  list(REMOVE_DUPLICATES found)
  file(REMOVE ${IMAGE})
  string(REPLACE ";" ", " found "${found}")
  message(FATAL_ERROR "${IMAGE} uses the heap: ${found}")
endif()
