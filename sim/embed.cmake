# cmake -DIN=file -DOUT=file.cpp -P embed.cmake: the file's text as a C string.
file(READ ${IN} _text)
string(REPLACE "\\" "\\\\" _text "${_text}")
string(REPLACE "\"" "\\\"" _text "${_text}")
string(REPLACE "\n" "\\n\"\n\"" _text "${_text}")
file(WRITE ${OUT} "// generated from sim/physics.toml by sim/embed.cmake\nnamespace glint { namespace sim {\nextern const char kPhysicsToml[];\nconst char kPhysicsToml[] =\n\"${_text}\";\n} }\n")
