# expect-key: 
# expect-text: empty
# nothing here
