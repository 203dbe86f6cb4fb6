# Generates onnx-ml.pb.{h,cc} for the GPU bundle's static ONNX messages (Debian ships them as a shared library
# only). Debian's onnx.proto is the non-ML form with the lite runtime; its installed onnx-ml.pb.h was made from
# the ML form with the full runtime. The two differences (TypeProto.Opaque, optimize_for) are put back here and
# the result must equal the installed header exactly, so the engine's objects and these messages agree.
#   cmake -D PROTOC=... -D SOURCE=/usr/include/onnx/onnx.proto -D INSTALLED=/usr/include/onnx/onnx-ml.pb.h
#         -D OUT=<folder> -P OnnxProto.cmake
file(READ ${SOURCE} proto)
string(REPLACE "option optimize_for = LITE_RUNTIME;\n" "" proto "${proto}")
string(REPLACE "    optional TensorShapeProto shape = 2;\n  }\n\n\n  oneof value {"
               "    optional TensorShapeProto shape = 2;\n  }\n\n  message Opaque {\n    optional string domain = 1;\n    optional string name = 2;\n  }\n\n  oneof value {"
               proto "${proto}")
string(REPLACE "SparseTensor sparse_tensor_type = 8;\n" "SparseTensor sparse_tensor_type = 8;\n    Opaque opaque_type = 7;\n"
               proto "${proto}")
file(MAKE_DIRECTORY ${OUT}/proto/onnx ${OUT}/gen)
file(WRITE ${OUT}/proto/onnx/onnx-ml.proto "${proto}")
execute_process(COMMAND ${PROTOC} --cpp_out=dllexport_decl=ONNX_API:${OUT}/gen -I${OUT}/proto onnx/onnx-ml.proto
                RESULT_VARIABLE status)
if(NOT status EQUAL 0)
    message(FATAL_ERROR "protoc failed on ${OUT}/proto/onnx/onnx-ml.proto")
endif()
file(SHA256 ${OUT}/gen/onnx/onnx-ml.pb.h made)
file(SHA256 ${INSTALLED} installed)
if(NOT made STREQUAL installed)
    message(FATAL_ERROR "the ONNX messages made from ${SOURCE} differ from ${INSTALLED}: Debian's onnx package "
                        "changed; update cmake/bundle/OnnxProto.cmake, or configure with -DVKFACE_BUNDLE=OFF")
endif()
