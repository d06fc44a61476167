# the name becomes OUT/<name>/: must not escape the results directory
name: ../../outside
