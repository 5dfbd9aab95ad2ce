# expect-key: 
# expect-text: empty
