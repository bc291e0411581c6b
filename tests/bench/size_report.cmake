# cmake -DSIZE=<size> -DNM=<nm> -DLIBRARY=<.a> -DPROBE=<elf> -DBASELINE=<elf>
#       -DTARGET_DESCRIPTION=<text> -P size_report.cmake
# The footprint table of the size target.

function(berkeley_size file out_text out_data out_bss)
  execute_process(COMMAND ${SIZE} -B ${file} OUTPUT_VARIABLE output RESULT_VARIABLE result)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "${SIZE} ${file} failed")
  endif()
  # Second line: text data bss dec hex filename.
  string(REGEX MATCH "\n[ \t]*([0-9]+)[ \t]+([0-9]+)[ \t]+([0-9]+)" row "${output}")
  set(${out_text} ${CMAKE_MATCH_1} PARENT_SCOPE)
  set(${out_data} ${CMAKE_MATCH_2} PARENT_SCOPE)
  set(${out_bss} ${CMAKE_MATCH_3} PARENT_SCOPE)
endfunction()

function(pad text width out)
  string(LENGTH "${text}" length)
  set(padded "${text}")
  while(length LESS width)
    string(PREPEND padded " ")
    math(EXPR length "${length} + 1")
  endwhile()
  set(${out} "${padded}" PARENT_SCOPE)
endfunction()

function(row label text data bss out)
  math(EXPR flash "${text} + ${data}")
  math(EXPR ram "${data} + ${bss}")
  set(line "${label}")
  string(LENGTH "${line}" length)
  while(length LESS 34)
    string(APPEND line " ")
    math(EXPR length "${length} + 1")
  endwhile()
  foreach(value IN ITEMS ${text} ${data} ${bss} ${flash} ${ram})
    pad("${value}" 9 cell)
    string(APPEND line "${cell}")
  endforeach()
  set(${out} "${line}" PARENT_SCOPE)
endfunction()

execute_process(COMMAND ${SIZE} -t ${LIBRARY} OUTPUT_VARIABLE library_table)
get_filename_component(library_name ${LIBRARY} NAME)

berkeley_size(${PROBE} probe_text probe_data probe_bss)
berkeley_size(${BASELINE} base_text base_data base_bss)
math(EXPR delta_text "${probe_text} - ${base_text}")
math(EXPR delta_data "${probe_data} - ${base_data}")
math(EXPR delta_bss "${probe_bss} - ${base_bss}")

set(header "image                                  text     data      bss    flash      RAM")
row("baseline (startup, no calibration)" ${base_text} ${base_data} ${base_bss} line_base)
row("Calibrator<float> probe" ${probe_text} ${probe_data} ${probe_bss} line_probe)
row("calibration (difference)" ${delta_text} ${delta_data} ${delta_bss} line_delta)

# The largest functions and objects the calibration brings in.
execute_process(COMMAND ${NM} --size-sort --reverse-sort -S -C ${PROBE}
  OUTPUT_VARIABLE symbols)
string(REPLACE "\n" ";" symbols "${symbols}")
set(largest)
set(count 0)
foreach(symbol IN LISTS symbols)
  if(count EQUAL 12)
    break()
  endif()
  if(symbol MATCHES "^[0-9a-f]+ ([0-9a-f]+) ([A-Za-z]) (.*)$")
    math(EXPR bytes "0x${CMAKE_MATCH_1}" OUTPUT_FORMAT DECIMAL)
    pad("${bytes}" 7 cell)
    string(SUBSTRING "${CMAKE_MATCH_3}" 0 100 name)
    string(APPEND largest "  ${cell}  ${CMAKE_MATCH_2}  ${name}\n")
    math(EXPR count "${count} + 1")
  endif()
endforeach()

message("
psocal footprint (${TARGET_DESCRIPTION}), bytes

${library_name}, every object as compiled (float and double, before --gc-sections):
${library_table}
Linked images (--gc-sections, newlib-nano, nosys; flash = text + data, RAM = data + bss,
stack not included):
${header}
${line_base}
${line_probe}
${line_delta}

Largest symbols of the probe (bytes, nm type, name):
${largest}")
